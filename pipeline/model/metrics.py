"""The paper's evaluation metrics and the two baselines: the training-mean grasp and nearest-neighbour
retrieval by backbone feature."""

from __future__ import annotations

import math

import torch
from torch import Tensor


def mean_joint_error_cm(pred: Tensor, gt: Tensor) -> Tensor:  # [N, 21, 3] metres -> [N]
    """Mean Euclidean error over the 21 joints, in centimetres."""
    return (pred - gt).norm(dim=-1).mean(-1) * 100


def rotation_error_deg(pred: Tensor, gt: Tensor) -> Tensor:  # [N, 3, 3] -> [N]
    """Geodesic angle between rotations, in degrees (atan2 form: accurate near 0 and 180)."""
    rel = pred.transpose(-1, -2) @ gt
    cos = (rel.diagonal(dim1=-2, dim2=-1).sum(-1) - 1) / 2
    sin = torch.stack([rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0],
                       rel[..., 1, 0] - rel[..., 0, 1]], -1).norm(dim=-1) / 2
    return torch.atan2(sin, cos) * 180 / math.pi


def translation_error_cm(pred: Tensor, gt: Tensor) -> Tensor:  # [N, 3] metres -> [N]
    return (pred - gt).norm(dim=-1) * 100


def project_to_rotation(m: Tensor) -> Tensor:  # [..., 3, 3]
    """The rotation nearest to m (SVD, determinant fixed to +1): the chordal mean of averaged rotations."""
    u, _, vt = torch.linalg.svd(m)
    fix = torch.ones(*m.shape[:-2], 3, dtype=m.dtype)
    fix[..., 2] = torch.sign(torch.linalg.det(u @ vt))
    return u @ torch.diag_embed(fix) @ vt


def nearest_neighbours(train: Tensor, query: Tensor) -> Tensor:  # [N, C], [M, C] -> [M] indices into train
    """The most similar training feature (cosine similarity) for each query."""
    a = torch.nn.functional.normalize(train, dim=-1)
    b = torch.nn.functional.normalize(query, dim=-1)
    return (b @ a.T).argmax(-1)
