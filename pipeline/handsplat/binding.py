"""The paper's binding of Gaussians to mesh faces: per-face frames, and Gaussians posed by them.

For face w with posed vertices V0, V1, V2: T_w is their centroid; R_w has the columns a1, a2, a3
normalised, with a1 = V2 - V1, a2 = a1 x (V0 - V1) (the normal) and a3 = a1 x a2; the scale is
k_w = (|a1| + |a2| / |V0 - V2|) / 2, a length (|a2| / |V0 - V2| is the face's height over the edge
V0V2). A Gaussian with local position x, rotation R and log-scales s is posed at T_w + k_w R_w x, with
rotation R_w R and log-scales s + log k_w.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from pipeline.core.rotations import matrix_to_quaternion, quaternion_multiply


@dataclass(frozen=True)
class FaceFrames:
    """Per-face frames of a batch of posed meshes."""

    centres: Tensor  # [B, F, 3]
    rotations: Tensor  # [B, F, 3, 3], columns a1, a2 (normal), a3, unit length
    scales: Tensor  # [B, F]


def face_frames(vertices: Tensor, faces: Tensor) -> FaceFrames:
    """The paper's T_w, R_w and k_w of every face.

    vertices: Tensor,  # [B, V, 3]
    faces: Tensor,  # [F, 3] long
    """
    v0, v1, v2 = vertices[:, faces[:, 0]], vertices[:, faces[:, 1]], vertices[:, faces[:, 2]]
    a1 = v2 - v1
    a2 = torch.linalg.cross(a1, v0 - v1)
    a3 = torch.linalg.cross(a1, a2)
    n1, n2, n3 = a1.norm(dim=-1), a2.norm(dim=-1), a3.norm(dim=-1)
    rot = torch.stack([a1 / n1[..., None], a2 / n2[..., None], a3 / n3[..., None]], -1)
    k = 0.5 * (n1 + n2 / (v0 - v2).norm(dim=-1))
    return FaceFrames(centres=(v0 + v1 + v2) / 3, rotations=rot, scales=k)


def pose_gaussians(frames: FaceFrames, face_index: Tensor, means: Tensor, quats: Tensor,
                   log_scales: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Posed means [B, G, 3], quaternions [B, G, 4] and log-scales [B, G, 3] of face-bound Gaussians.

    face_index: Tensor,  # [G] long
    means: Tensor,  # [G, 3] local positions, in units of the face's k
    quats: Tensor,  # [G, 4] local rotations, w x y z
    log_scales: Tensor,  # [G, 3] local, in units of k
    """
    centre, rot, k = frames.centres[:, face_index], frames.rotations[:, face_index], frames.scales[:, face_index]
    posed_means = centre + k[..., None] * (rot * means[None, :, None, :]).sum(-1)
    face_quats = matrix_to_quaternion(frames.rotations)[:, face_index]  # per face, then gathered: cheaper
    posed_quats = quaternion_multiply(face_quats, torch.nn.functional.normalize(quats, dim=-1)[None])
    return posed_means, posed_quats, log_scales[None] + torch.log(k)[..., None]


def local_coordinates(frames: FaceFrames, face_index: Tensor, points: Tensor) -> Tensor:
    """Local positions [G, 3] of world points [G, 3] in their faces' frames (batch element 0)."""
    centre, rot, k = frames.centres[0, face_index], frames.rotations[0, face_index], frames.scales[0, face_index]
    return torch.einsum("gji,gj->gi", rot, points - centre) / k[:, None]
