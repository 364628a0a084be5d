"""The photometric feedback: predicted hands rendered with their objects' 3DGS models from the predefined grasp
views (cropped around hand and object) and compared with the grasp images by L_img, and the check that L_img
tells a ground-truth grasp from a perturbed one."""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial.transform import Rotation
from torch import Tensor

from pipeline.hand import HandLayer
from pipeline.hand.frames import to_object
from pipeline.handsplat.scene import render_scene
from pipeline.model.data import Examples, GraspViews
from pipeline.model.losses import image_loss
from pipeline.model.regressor import Prediction
from pipeline.splat.gaussians import Gaussians
from pipeline.splat.losses import photometric_loss_per_image
from pipeline.splat.render import render

PERTURBATIONS = ("translated_1cm", "rotated_15deg", "mean_grasp", "no_hand")


def photometric(pred: Prediction, e: Examples, index: Tensor, views: GraspViews, hand: Gaussians,
                objects: dict[str, Gaussians], layer: HandLayer, size: int, backend: str,
                gen: torch.Generator | None) -> Tensor:
    """L_img of the predicted hands with their objects' 3DGS, each from one random predefined view (its first
    without gen)."""
    rot, transl = to_object(pred.wrist_rot, pred.transl, e.wrist_offset[index], e.cam_to_object[index])
    picks = [0 if gen is None else int(torch.randint(len(views.images[e.grasp_ids[i]]), (1,), generator=gen))
             for i in index]
    gids = [e.grasp_ids[i] for i in index]
    viewmats = torch.stack([views.viewmats[g][k:k + 1] for g, k in zip(gids, picks, strict=True)])
    Ks = torch.stack([views.Ks[g][k:k + 1] for g, k in zip(gids, picks, strict=True)])
    targets = torch.stack([views.images[g][k] for g, k in zip(gids, picks, strict=True)])
    out = render_scene(hand, layer, layer.sealed_faces, rot, pred.joint_rots, e.betas[index], transl,
                       [objects[e.object_ids[i]] for i in index], None, viewmats, Ks, size, size,
                       torch.ones(3, device=targets.device), backend)
    return image_loss(out.rgb[:, 0], targets)


@torch.no_grad()
def view_losses(rot: Tensor, joint_rots: Tensor, betas: Tensor, transl: Tensor, obj: Gaussians, hand: Gaussians | None,
                layer: HandLayer, viewmats: Tensor, Ks: Tensor, targets: Tensor, backend: str) -> Tensor:
    """L_img [V] of one hand (object frame: rotation [3, 3], joints [15, 3, 3], betas [10], translation [3]) with
    its object seen by V views (viewmats [V, 4, 4], Ks [V, 3, 3], targets [V, S, S, 3]); hand None: the object
    alone."""
    size, white = targets.shape[1], torch.ones(3)
    if hand is None:
        rgb = render(obj.means, obj.quats, obj.log_scales, obj.opacity_logits, obj.sh, viewmats, Ks, size, size,
                     white, backend).rgb
    else:
        rgb = render_scene(hand, layer, layer.sealed_faces, rot[None], joint_rots[None], betas[None], transl[None],
                           [obj], None, viewmats[None], Ks[None], size, size, white, backend).rgb[0]
    return photometric_loss_per_image(rgb.clamp(0, 1), targets)


def _turned(rot: Tensor, rng: np.random.Generator, degrees: float) -> Tensor:
    axis = rng.normal(size=3)
    turn = Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.deg2rad(degrees)).as_matrix()
    return torch.as_tensor(turn, dtype=rot.dtype) @ rot


def discrimination(e: Examples, index: list[int], views: GraspViews, hand: Gaussians, objects: dict[str, Gaussians],
                   layer: HandLayer, mean: Prediction, backend: str, seed: int = 0) -> dict[str, np.ndarray]:
    """L_img per grasp view of the ground-truth grasp of every example in index (canonical input views) and of
    the same grasp moved 1 cm, turned 15 degrees about the wrist, replaced by the mean grasp (one, camera frame)
    or left out: {"ground_truth" and each of PERTURBATIONS: losses over all the views}."""
    rng = np.random.default_rng(seed)
    out: dict[str, list] = {name: [] for name in ("ground_truth", *PERTURBATIONS)}
    for i in index:
        gid, obj = e.grasp_ids[i], objects[e.object_ids[i]]
        vm, Ks, targets = views.viewmats[gid], views.Ks[gid], views.images[gid]
        rot, transl = (t[0] for t in to_object(e.wrist_rot[i:i + 1], e.transl[i:i + 1], e.wrist_offset[i:i + 1],
                                               e.cam_to_object[i:i + 1]))
        joints = layer.full_pose(e.hand_pose[i:i + 1])[0]
        mean_rot, mean_transl = (t[0] for t in to_object(mean.wrist_rot[:1], mean.transl[:1], e.wrist_offset[i:i + 1],
                                                         e.cam_to_object[i:i + 1]))
        step = rng.normal(size=3)
        cases = {"ground_truth": (rot, joints, transl),
                 "translated_1cm": (rot, joints, transl + torch.as_tensor(0.01 * step / np.linalg.norm(step),
                                                                          dtype=transl.dtype)),
                 "rotated_15deg": (_turned(rot, rng, 15.0), joints, transl),
                 "mean_grasp": (mean_rot, mean.joint_rots[0], mean_transl)}
        for name, (r, j, t) in cases.items():
            out[name].append(view_losses(r, j, e.betas[i], t, obj, hand, layer, vm, Ks, targets, backend).numpy())
        out["no_hand"].append(view_losses(rot, joints, e.betas[i], transl, obj, None, layer, vm, Ks, targets,
                                          backend).numpy())
    return {name: np.concatenate(v) if v else np.zeros(0) for name, v in out.items()}
