"""The paper's training losses: L_mano's five terms with their weights, and the photometric schedule."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from pipeline.splat.losses import photometric_loss

# The paper's lambdas, and ours for the 2D joints: the soft-argmax joints against the ground-truth joints
# projected into the input camera (the paper leaves them unsupervised; 0 restores that). Training keeps the
# 2D term at full weight throughout, outside the alpha schedule.
WEIGHTS = {"verts": 1e-4, "joints": 1e-4, "pose": 10.0, "transl": 10.0, "reg": 1.0, "joints2d": 100.0}


@dataclass
class ManoTerms:
    """Predicted and ground-truth quantities the MANO loss compares (millimetres for positions)."""

    verts: Tensor  # [B, 778, 3] mm
    joints: Tensor  # [B, 21, 3] mm
    rotations: Tensor  # [B, 16, 3, 3] wrist then the 15 joints
    transl: Tensor  # [B, 3] normalised wrist translation
    joints2d: Tensor  # [B, 21, 2] joints in the input image, over the image size


def mano_losses(pred: ManoTerms, gt: ManoTerms, weights: dict[str, float] = WEIGHTS) -> dict[str, Tensor]:
    """Each weighted term of L_mano and the 2D joint term (a zero weight drops a term, as the ablations do), and
    L_mano, the sum of the paper's five."""
    eye = torch.eye(3, dtype=pred.rotations.dtype)
    terms = {"verts": ((pred.verts - gt.verts) ** 2).sum(-1).mean(),
             "joints": ((pred.joints - gt.joints) ** 2).sum(-1).mean(),
             "pose": ((pred.rotations - gt.rotations) ** 2).sum((-1, -2)).mean(),
             "transl": ((pred.transl - gt.transl) ** 2).sum(-1).mean(),
             "reg": ((pred.rotations[:, 1:] - eye) ** 2).sum((-1, -2)).mean(),
             "joints2d": ((pred.joints2d - gt.joints2d) ** 2).sum(-1).mean()}
    out = {name: weights[name] * value for name, value in terms.items()}
    out["mano"] = sum(v for name, v in out.items() if name != "joints2d")  # the paper's L_mano
    return out


def image_loss(render: Tensor, target: Tensor) -> Tensor:  # [B, H, W, 3]
    """L_img = 0.8 L1 + 0.2 (1 - SSIM)."""
    return photometric_loss(render, target)


def alpha_schedule(epoch: int, epochs: int, warmup: int = 0) -> float:
    """The paper's alpha = 0.5 (1 + cos(pi o_curr / o_last)) for epoch o_curr = e of 0 to o_last = E - 1: 1 (MANO
    loss only) at the first epoch, 0 (photometric only) at the last; with warmup, alpha stays 1 for the first
    warmup epochs and the cosine runs over the rest (a single epoch left keeps alpha 1)."""
    e, span = max(0, epoch - warmup), max(1, epochs - 1 - warmup)
    return 0.5 * (1 + math.cos(math.pi * min(e, span) / span))
