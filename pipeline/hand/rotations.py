"""Rotation conversions in torch, batched over leading dimensions."""

from __future__ import annotations

import torch
from torch import Tensor


def axis_angle_to_matrix(rotvec: Tensor) -> Tensor:  # [..., 3] -> [..., 3, 3]
    """Rodrigues' formula with gradients that stay finite at zero rotation."""
    angle_sq = (rotvec * rotvec).sum(-1, keepdim=True)
    small = angle_sq < 1e-12
    angle = torch.sqrt(torch.where(small, torch.ones_like(angle_sq), angle_sq))
    # Taylor expansions near zero keep sin(a)/a and (1-cos(a))/a^2 smooth.
    sinc = torch.where(small, 1 - angle_sq / 6, torch.sin(angle) / angle)
    cosc = torch.where(small, 0.5 - angle_sq / 24, (1 - torch.cos(angle)) / (angle * angle))
    x, y, z = rotvec.unbind(-1)
    zero = torch.zeros_like(x)
    skew = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).reshape(*rotvec.shape[:-1], 3, 3)
    eye = torch.eye(3, dtype=rotvec.dtype, device=rotvec.device).expand_as(skew)
    return eye + sinc[..., None] * skew + cosc[..., None] * (skew @ skew)
