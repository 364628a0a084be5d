"""Fitting the face-bound hand model to the render stage's hand views, whose poses are known."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from pipeline.core.views import Views, load_views
from pipeline.hand import HandAsset, HandLayer
from pipeline.handsplat.binding import FaceFrames, face_frames, pose_gaussians
from pipeline.handsplat.model import bind_to_faces, faces_of
from pipeline.splat.densify import DensifySettings
from pipeline.splat.fit import FitSettings, evaluate, fit, with_iterations
from pipeline.splat.gaussians import Gaussians, observed_colors

# The hand fit as tuned: 400 steps densifying from 15% to 80% of the run every 40 steps, in local units (a
# Gaussian's position and scale are in multiples of its face's k, about 6 mm).
HAND_FIT = FitSettings(iterations=400, lr_means=2e-3, lr_scales=1e-2, lr_sh0=1e-2, lr_shN=1e-3,
                       densify=DensifySettings(start=60, stop=320, every=40, small_scale=0.5, large_scale=4.0))


@dataclass(frozen=True)
class HandFitSettings:
    """Gaussians per face, colour degree, steps, backend, seed (params: fit_hand) and the binding regularisers.

    The regularisers keep Gaussians near their faces, as GaussianAvatars does: position_weight x the
    mean excess of |local position| over position_limit, and scale_weight x the mean excess of the
    local scales over scale_limit (both in units of the face's k).
    """

    per_face: int = 2
    sh_degree: int = 1
    iterations: int = 400
    backend: str = "auto"
    seed: int = 0
    position_weight: float = 0.01
    position_limit: float = 1.0
    scale_weight: float = 1.0
    scale_limit: float = 0.6

    def fit(self) -> FitSettings:
        """HAND_FIT run for iterations steps (densifying over the same fractions of the run), on backend, from seed."""
        return dataclasses.replace(with_iterations(HAND_FIT, self.iterations), backend=self.backend, seed=self.seed)


def pose_frames(asset: HandAsset, hand_poses: np.ndarray) -> FaceFrames:
    """Face frames [P, F] of absolute (flat-mean) hand poses [P, 45] with zero global rotation and translation."""
    layer = HandLayer(asset, flat_hand_mean=True)
    with torch.no_grad():
        verts = layer(torch.zeros(len(hand_poses), 3), torch.as_tensor(hand_poses, dtype=torch.float32)).vertices
    return face_frames(verts, faces_of(asset))


def _pick(frames: FaceFrames, index: Tensor) -> FaceFrames:
    return FaceFrames(frames.centres[index], frames.rotations[index], frames.scales[index])


def placement(frames: FaceFrames, view_pose: Tensor):
    """A fit placement: the model posed with the frames of view k's pose (view_pose [V] indexes frames)."""
    def place(model: Gaussians, k: int) -> tuple[Tensor, Tensor, Tensor]:
        posed = pose_gaussians(_pick(frames, view_pose[k:k + 1]), model.face_index, model.means, model.quats,
                               model.log_scales)
        return tuple(t[0] for t in posed)

    return place


def penalty(s: HandFitSettings):
    """The binding regularisers of s as a fit penalty."""
    def loss(model: Gaussians) -> Tensor:
        far = torch.relu(model.means.norm(dim=-1) - s.position_limit).mean()
        big = torch.relu(model.log_scales.exp() - s.scale_limit).mean()
        return s.position_weight * far + s.scale_weight * big

    return loss


def _colour_init(model: Gaussians, views: Views, depths: np.ndarray, place) -> None:
    """Mid-grey Gaussians take the mean colour of the training pixels that see them."""
    total, seen = np.zeros((len(model), 3)), np.zeros(len(model))
    for k in range(len(views)):
        with torch.no_grad():
            means = place(model, k)[0].numpy()
        colors, hit = observed_colors(means, views.images[k:k + 1].numpy(), depths[k:k + 1],
                                      views.viewmats[k:k + 1].numpy(), views.Ks[k:k + 1].numpy())
        total += colors * hit[:, None]
        seen += hit
    ok = seen > 0
    model.set_colors(total[ok] / seen[ok, None], ok)


def fit_hand(asset: HandAsset, view_rows: list[dict], poses: list[dict], s: HandFitSettings,
             base: Path) -> tuple[Gaussians, list[dict], list]:
    """Fit the bound model to the train-split hand views; returns it, per-view held-out scores
    (view_id, pose_id, psnr, ssim) and (ground truth, render) pairs of held-out views."""
    row_of_pose = {p["pose_id"]: i for i, p in enumerate(poses)}
    frames = pose_frames(asset, np.asarray([p["hand_pose"] for p in poses], np.float32))
    train_rows = [r for r in view_rows if r["split"] == "train"]
    test_rows = [r for r in view_rows if r["split"] == "test"]
    if not train_rows or not test_rows:
        raise ValueError(f"need train and held-out hand views, got {len(train_rows)} and {len(test_rows)} "
                         "(a pose is held out every render.heldout_every poses: raise render.hand_poses)")
    train, depths = load_views(train_rows, base)
    test, _ = load_views(test_rows, base)
    train_place = placement(frames, torch.as_tensor([row_of_pose[r["pose_id"]] for r in train_rows]))
    test_place = placement(frames, torch.as_tensor([row_of_pose[r["pose_id"]] for r in test_rows]))
    settings = s.fit()
    model = bind_to_faces(asset, s.per_face, s.sh_degree, settings.seed)
    _colour_init(model, train, depths, train_place)
    fit(model, train, settings, 1.0, place=train_place, penalty=penalty(s), progress="hand fit")
    renders, psnr, ssim = evaluate(model, test, settings, place=test_place)
    scores = [{"view_id": r["view_id"], "pose_id": r["pose_id"], "psnr": float(p), "ssim": float(q)}
              for r, p, q in zip(test_rows, psnr, ssim, strict=True)]
    return model, scores, list(zip(test.images.numpy(), renders.numpy(), strict=True))
