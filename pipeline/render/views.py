"""What the render stage draws for one object: its views on a sphere, and per grasp the input images (the
canonical camera, then jittered ones) and the hand with the object from the predefined viewpoints."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import trimesh
from scipy.spatial.transform import Rotation

from pipeline.core import camera, ids
from pipeline.hand import HandLayer
from pipeline.hand.asset import HandAsset
from pipeline.render.cameras import orbit
from pipeline.render.records import encode_view, view_row
from pipeline.render.renderer import HAND, Renderer
from pipeline.render.skin import skin_colors


@dataclass(frozen=True)
class RenderSettings:
    """Sizes and counts; the paper used 200 object views at 512 px."""

    size: int = 128
    fov_deg: float = camera.INPUT_FOV_DEG
    object_views: int = 64
    supersample: int = 2  # s x s samples per pixel, averaged: anti-aliased images (OSMesa has no MSAA)
    heldout_every: int = 8  # every n-th object view (and hand pose) is held out for evaluation
    grasp_views: int = 8  # the predefined viewpoints the photometric loss samples from
    input_views: int = 4  # input images per grasp: the canonical one, then jittered cameras (training augmentation)
    hand_poses: int = 12  # poses of the hand alone: open, grasp poses, then synergy samples
    hand_views: int = 6  # views of each hand pose


def hand_mesh(layer: HandLayer, asset: HandAsset, grasp: dict) -> trimesh.Trimesh:
    """The hand of a grasps-table row, posed in the object's frame, its wrist capped."""
    def t(key):
        return torch.as_tensor(np.asarray(grasp[key], np.float32))[None]

    with torch.no_grad():
        verts = layer(t("hand_rot"), t("hand_pose"), t("betas"), t("hand_trans")).vertices[0].numpy()
    return trimesh.Trimesh(verts, asset.sealed_faces, vertex_colors=skin_colors(asset), process=False)


def input_camera_in_object_frame(grasp: dict, start_rot: np.ndarray, start_trans: np.ndarray) -> np.ndarray:
    """The grasp's world-frame input camera expressed in the object's frame at the sequence start."""
    to_world = np.eye(4)
    to_world[:3, :3] = Rotation.from_rotvec(start_rot).as_matrix()
    to_world[:3, 3] = start_trans
    return np.linalg.inv(to_world) @ np.asarray(grasp["input_camera"], np.float64).reshape(4, 4)


def input_cameras(grasp: dict, start_pose: tuple, count: int) -> list[tuple[str, np.ndarray]]:
    """(kind, camera-to-object [4, 4]): the canonical input camera, then count - 1 jittered about the object,
    seeded by the grasp id."""
    c2w = input_camera_in_object_frame(grasp, *start_pose)
    rng = np.random.default_rng(ids.stable_hash(grasp["sequence_id"]))
    return [("input", c2w)] + [("input_aug", camera.jitter_camera(c2w, np.zeros(3), rng)) for _ in range(count - 1)]


def render_object_views(renderer: Renderer, object_id: str, vertices: np.ndarray, s: RenderSettings) -> list[dict]:
    """Views of the object alone on a sphere around it (the scene holds the object only), PNGs named after
    the object."""
    radius = camera.distance_for_fov(camera.bounding_radius(vertices), s.fov_deg, fill=0.8)
    rows = []
    for k, c2w in enumerate(orbit(np.zeros(3), radius, s.object_views, upper_only=False)):
        view_id = f"{object_id}-object-{k:03d}"
        split = "test" if (k % s.heldout_every) == s.heldout_every - 1 else "train"
        rows.append(view_row(view_id, "object", object_id, None, split, c2w,
                             encode_view(renderer.render(c2w), view_id, object_id), s))
    return rows


def render_grasp_views(renderer: Renderer, layer: HandLayer, asset: HandAsset, object_id: str, vertices: np.ndarray,
                       grasp: dict, start_pose: tuple, s: RenderSettings) -> list[dict]:
    """The input images (object alone: the canonical camera, then jittered ones) and hand + object from the
    predefined viewpoints."""
    grasp_id = grasp["sequence_id"]
    stem = grasp_id.replace("/", "-")
    renderer.set_mesh(HAND, None)
    rows = []
    for k, (kind, c2w) in enumerate(input_cameras(grasp, start_pose, s.input_views)):
        view_id = f"{stem}-input" + (f"-{k:02d}" if k else "")
        rows.append(view_row(view_id, kind, object_id, grasp_id, "train", c2w,
                             encode_view(renderer.render(c2w), view_id, object_id), s))
    renderer.set_mesh(HAND, hand_mesh(layer, asset, grasp))
    radius = camera.distance_for_fov(camera.bounding_radius(vertices) + 0.1, s.fov_deg, fill=0.9)
    for k, view in enumerate(orbit(np.zeros(3), radius, s.grasp_views, upper_only=True)):
        view_id = f"{stem}-view-{k:02d}"
        rows.append(view_row(view_id, "grasp", object_id, grasp_id, "train", view,
                             encode_view(renderer.render(view), view_id, object_id), s))
    renderer.set_mesh(HAND, None)
    return rows
