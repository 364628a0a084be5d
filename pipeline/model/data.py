"""Training examples from the dataset tables: input images and the grasps' MANO parameters in the
input camera's frame, plus the predefined grasp views the photometric loss draws from."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch
from PIL import Image
from torch import Tensor

from pipeline.core.camera import row_cameras
from pipeline.core.rotations import axis_angle_to_matrix
from pipeline.core.views import decode_labels, read_pngs
from pipeline.hand.frames import to_camera


@dataclass
class Examples:
    """N input images of grasps (a grasp may have several) and the hand in each input camera's frame (OpenCV)."""

    grasp_ids: list[str]
    object_ids: list[str]
    images: Tensor  # [N, 3, S, S] in [0, 1]
    wrist_rot: Tensor  # [N, 3, 3] MANO global rotation, camera frame
    hand_pose: Tensor  # [N, 45] the grasps table's convention (minus hands_mean)
    betas: Tensor  # [N, 10]
    transl: Tensor  # [N, 3] MANO translation, camera frame (the wrist is at transl + J0)
    wrist_offset: Tensor  # [N, 3] J0 of the rest hand with these betas
    cam_to_object: Tensor  # [N, 4, 4] the input camera in the object's frame
    intrinsics: Tensor  # [N, 3, 3] the input camera's, over the image size (x and y in [0, 1] across the image)

    def __len__(self) -> int:
        return len(self.grasp_ids)

    def to(self, device: str) -> "Examples":
        """These examples with every tensor on device."""
        return Examples(self.grasp_ids, self.object_ids,
                        *(getattr(self, f).to(device) for f in ("images", "wrist_rot", "hand_pose", "betas", "transl",
                                                                 "wrist_offset", "cam_to_object", "intrinsics")))

    def subset(self, index: list[int]) -> "Examples":
        pick = lambda t: t[index]  # noqa: E731
        return Examples([self.grasp_ids[i] for i in index], [self.object_ids[i] for i in index],
                        *(pick(getattr(self, f)) for f in ("images", "wrist_rot", "hand_pose", "betas", "transl",
                                                            "wrist_offset", "cam_to_object", "intrinsics")))


def _image(png: bytes, size: int) -> np.ndarray:
    with Image.open(io.BytesIO(png)) as img:
        return np.asarray(img.convert("RGB").resize((size, size), Image.BILINEAR), np.float32) / 255


def load_examples(grasps: pa.Table, views: pa.Table, size: int, base: Path,
                  kinds: tuple[str, ...] = ("input",)) -> Examples:
    """One example per input view of kinds (the canonical "input", and "input_aug" for augmentation) of every
    grasp, with its image resized to size x size, sorted by view id (a grasp's canonical view first)."""
    by_id = {g["sequence_id"]: g for g in grasps.to_pylist()}
    inputs = sorted((r for r in views.to_pylist() if r["kind"] in kinds and r["grasp_id"] in by_id),
                    key=lambda r: r["view_id"])
    if not inputs:
        raise ValueError("no grasp has an input view: run the render stage first")
    rows = [by_id[r["grasp_id"]] for r in inputs]
    f = lambda key: torch.as_tensor(np.asarray([g[key] for g in rows], np.float32))  # noqa: E731
    c2w = torch.as_tensor(np.asarray([r["camera_to_world"] for r in inputs], np.float32)).reshape(-1, 4, 4)
    offset = f("wrist") - f("hand_trans")
    rot, transl = to_camera(axis_angle_to_matrix(f("hand_rot")), f("hand_trans"), offset, c2w)
    images = np.stack([_image(png, size) for png in read_pngs(inputs, base)])
    _, Ks = row_cameras(inputs)
    Ks[:, 0] /= np.asarray([r["width"] for r in inputs])[:, None]
    Ks[:, 1] /= np.asarray([r["height"] for r in inputs])[:, None]
    return Examples([g["sequence_id"] for g in rows], [g["object_id"] for g in rows],
                    torch.as_tensor(images).permute(0, 3, 1, 2).contiguous(), rot, f("hand_pose"), f("betas"),
                    transl, offset, c2w, torch.as_tensor(Ks, dtype=torch.float32))


def project(points: Tensor, K: Tensor) -> Tensor:  # [B, J, 3] camera frame, [B, 3, 3] -> [B, J, 2]
    """Pinhole projection of camera-frame points (OpenCV axes)."""
    uvw = torch.einsum("bij,bkj->bki", K, points)
    return uvw[..., :2] / uvw[..., 2:].clamp_min(1e-6)


@dataclass
class GraspViews:
    """The predefined hand + object views of each grasp, for the photometric loss (object frame)."""

    images: dict[str, Tensor]  # grasp id -> [V, R, R, 3] at the loss's resolution
    viewmats: dict[str, Tensor]  # [V, 4, 4] world-to-camera
    Ks: dict[str, Tensor]  # [V, 3, 3] scaled to the loss's resolution

    def to(self, device: str) -> "GraspViews":
        """These views with every tensor on device."""
        move = lambda d: {k: v.to(device) for k, v in d.items()}  # noqa: E731
        return GraspViews(move(self.images), move(self.viewmats), move(self.Ks))


def crop_box(mask: np.ndarray, margin: float) -> tuple[float, float, float]:  # [H, W] labels
    """(x0, y0, side) in pixels of the square around everything mask labels (hand and object), widened by margin
    of its side on every edge; the whole image when the mask is empty."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return 0.0, 0.0, float(max(mask.shape))
    side = max(xs.max() + 1 - xs.min(), ys.max() + 1 - ys.min()) * (1 + 2 * margin)
    cx, cy = (xs.min() + xs.max() + 1) / 2, (ys.min() + ys.max() + 1) / 2
    return float(cx - side / 2), float(cy - side / 2), float(side)


def _cropped(png: bytes, box: tuple[float, float, float], size: int) -> np.ndarray:
    """The image's square box (white beyond its edges, as the renders' background) resized to size x size with
    the same filter as a whole view, in [0, 1]."""
    x0, y0, side = box
    pad = int(np.ceil(side))
    with Image.open(io.BytesIO(png)) as img:
        canvas = Image.new("RGB", (img.width + 2 * pad, img.height + 2 * pad), (255, 255, 255))
        canvas.paste(img.convert("RGB"), (pad, pad))
    out = canvas.resize((size, size), Image.BILINEAR, box=(x0 + pad, y0 + pad, x0 + pad + side, y0 + pad + side))
    return np.asarray(out, np.float32) / 255


def load_grasp_views(views: pa.Table, grasp_ids: list[str], size: int, base: Path,
                     crop_margin: float | None = None) -> GraspViews:
    """Each grasp's grasp views at size x size, intrinsics changed alike: the whole view resized, or with
    crop_margin the square around hand and object (from the view's labels) widened by that margin."""
    out = GraspViews({}, {}, {})
    wanted = set(grasp_ids)
    by_grasp: dict[str, list[dict]] = {}
    for r in views.to_pylist():
        if r["kind"] == "grasp" and r["grasp_id"] in wanted:
            by_grasp.setdefault(r["grasp_id"], []).append(r)
    for gid, rows in by_grasp.items():
        rows.sort(key=lambda r: r["view_id"])
        pngs = read_pngs(rows, base)
        if crop_margin is None:
            boxes = [(0.0, 0.0, float(r["width"])) for r in rows]
            images = [_image(png, size) for png in pngs]
        else:
            boxes = [crop_box(decode_labels(mask), crop_margin) for mask in read_pngs(rows, base, "mask")]
            images = [_cropped(png, box, size) for png, box in zip(pngs, boxes, strict=True)]
        c2w, Ks = row_cameras(rows)
        for K, (x0, y0, side) in zip(Ks, boxes, strict=True):
            K[:2] = (K[:2] - np.array([[0, 0, x0], [0, 0, y0]])) * (size / side)
        out.images[gid] = torch.as_tensor(np.stack(images))
        out.viewmats[gid] = torch.linalg.inv(torch.as_tensor(c2w, dtype=torch.float32))
        out.Ks[gid] = torch.as_tensor(Ks, dtype=torch.float32)
    return out
