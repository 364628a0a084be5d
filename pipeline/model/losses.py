"""The paper's training losses: L_mano's five terms with their weights, and the photometric schedule."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from pipeline.splat.losses import photometric_loss

WEIGHTS = {"verts": 1e-4, "joints": 1e-4, "pose": 10.0, "transl": 10.0, "reg": 1.0}  # the paper's lambdas


@dataclass
class ManoTerms:
    """Predicted and ground-truth quantities the MANO loss compares (millimetres for positions)."""

    verts: Tensor  # [B, 778, 3] mm
    joints: Tensor  # [B, 21, 3] mm
    rotations: Tensor  # [B, 16, 3, 3] wrist then the 15 joints
    transl: Tensor  # [B, 3] normalised wrist translation


def mano_losses(pred: ManoTerms, gt: ManoTerms, weights: dict[str, float] = WEIGHTS) -> dict[str, Tensor]:
    """Each weighted term of L_mano (a zero weight drops a term, as the ablations do) and their sum."""
    eye = torch.eye(3, dtype=pred.rotations.dtype)
    terms = {"verts": ((pred.verts - gt.verts) ** 2).sum(-1).mean(),
             "joints": ((pred.joints - gt.joints) ** 2).sum(-1).mean(),
             "pose": ((pred.rotations - gt.rotations) ** 2).sum((-1, -2)).mean(),
             "transl": ((pred.transl - gt.transl) ** 2).sum(-1).mean(),
             "reg": ((pred.rotations[:, 1:] - eye) ** 2).sum((-1, -2)).mean()}
    out = {name: weights[name] * value for name, value in terms.items()}
    out["mano"] = sum(out.values())
    return out


def image_loss(render: Tensor, target: Tensor) -> Tensor:  # [B, H, W, 3]
    """L_img = 0.8 L1 + 0.2 (1 - SSIM)."""
    return photometric_loss(render, target)


def alpha_schedule(epoch: int, epochs: int) -> float:
    """alpha = 0.5 (1 + cos(pi e / E)): 1 (MANO loss only) at the start, 0 (photometric only) at the end."""
    return 0.5 * (1 + math.cos(math.pi * epoch / max(1, epochs)))
