"""Rendering hand + object scenes for the photometric loss: the bound hand posed by MANO parameters,
concatenated with object models placed by their poses, through the rasteriser seam.

View-dependent colour (SH degree > 0) of a placed object is evaluated in world directions, as if the
object were not rotated; its degree-0 colour is exact for any pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from pipeline.core.rotations import matrix_to_quaternion, quaternion_multiply
from pipeline.hand import HandLayer
from pipeline.handsplat.binding import face_frames, pose_gaussians
from pipeline.splat.gaussians import Gaussians
from pipeline.splat.render import render


@dataclass(frozen=True)
class SceneRender:
    """Renders of a batch of scenes."""

    rgb: Tensor  # [B, C, H, W, 3]
    alpha: Tensor  # [B, C, H, W, 1]
    hand_means: Tensor  # [B, G, 3] the posed hand Gaussians' centres


def pad_sh(sh: Tensor, coeffs: int) -> Tensor:  # [N, K, 3] -> [N, coeffs, 3]
    """SH coefficients padded with zeros to a higher degree."""
    return torch.cat([sh, sh.new_zeros(sh.shape[0], coeffs - sh.shape[1], 3)], 1)


def _placed(obj: Gaussians, pose: Tensor | None) -> tuple[Tensor, Tensor]:  # pose [4, 4] object-to-world
    if pose is None:
        return obj.means, obj.quats
    q = matrix_to_quaternion(pose[:3, :3])
    return obj.means @ pose[:3, :3].T + pose[:3, 3], quaternion_multiply(q, obj.quats)


def render_scene(hand: Gaussians, layer: HandLayer, faces: Tensor, global_orient: Tensor, hand_pose: Tensor,
                 betas: Tensor, transl: Tensor, objects: list[Gaussians], object_poses: Tensor | None,
                 viewmats: Tensor, Ks: Tensor, width: int, height: int, background: Tensor | None = None,
                 backend: str = "auto") -> SceneRender:
    """Render B hand + object scenes, differentiably w.r.t. the MANO parameters (and the models).

    global_orient: Tensor,  # [B, 3] axis-angle (or [B, 3, 3])
    hand_pose: Tensor,  # [B, 45] in the layer's convention (flat_hand_mean or not)
    betas: Tensor,  # [B, 10]
    transl: Tensor,  # [B, 3]
    objects: list,  # B object models (or one, shared)
    object_poses: Tensor,  # [B, 4, 4] object-to-world, or None: objects already in the world frame
    viewmats: Tensor,  # [B, C, 4, 4] world-to-camera
    Ks: Tensor,  # [B, C, 3, 3]
    """
    verts = layer(global_orient, hand_pose, betas, transl).vertices
    means, quats, log_scales = pose_gaussians(face_frames(verts, faces), hand.face_index, hand.means, hand.quats,
                                              hand.log_scales)
    rgb, alpha = [], []
    for b in range(verts.shape[0]):
        obj = objects[b] if len(objects) > 1 else objects[0]
        coeffs = max(hand.sh.shape[1], obj.sh.shape[1])
        obj_means, obj_quats = _placed(obj, None if object_poses is None else object_poses[b])
        out = render(torch.cat([means[b], obj_means]), torch.cat([quats[b], obj_quats]),
                     torch.cat([log_scales[b], obj.log_scales]), torch.cat([hand.opacity_logits, obj.opacity_logits]),
                     torch.cat([pad_sh(hand.sh, coeffs), pad_sh(obj.sh, coeffs)]), viewmats[b], Ks[b], width,
                     height, background, backend)
        rgb.append(out.rgb), alpha.append(out.alpha)
    return SceneRender(rgb=torch.stack(rgb), alpha=torch.stack(alpha), hand_means=means)
