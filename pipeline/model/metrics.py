"""The paper's evaluation metrics (mean joint error, wrist rotation and translation errors), the alignments that
separate where a hand is from how it is shaped (root-aligned and Procrustes-aligned MJE), and the helpers of the
two baselines: the training-mean grasp and nearest-neighbour retrieval by backbone feature."""

from __future__ import annotations

import math

import torch
from torch import Tensor


def mean_joint_error_cm(pred: Tensor, gt: Tensor) -> Tensor:  # [N, 21, 3] metres -> [N]
    """Mean Euclidean error over the 21 joints, in centimetres."""
    return (pred - gt).norm(dim=-1).mean(-1) * 100


def root_aligned_mje_cm(pred: Tensor, gt: Tensor) -> Tensor:  # [N, 21, 3] metres -> [N]
    """MJE after moving both hands' wrists (joint 0) to the origin: the hand's shape and orientation only."""
    return mean_joint_error_cm(pred - pred[:, :1], gt - gt[:, :1])


def procrustes_mje_cm(pred: Tensor, gt: Tensor) -> Tensor:  # [N, 21, 3] metres -> [N]
    """MJE after the similarity (rotation, scale, translation) that best fits pred to gt (Umeyama): the articulation
    only, as PA-MPJPE."""
    p, g = pred.double() - pred.double().mean(1, keepdim=True), gt.double() - gt.double().mean(1, keepdim=True)
    u, sv, vt = torch.linalg.svd(p.transpose(1, 2) @ g)  # [N, 3, 3]
    d = torch.ones_like(sv)
    d[:, -1] = torch.sign(torch.linalg.det(u @ vt))
    rot = u @ torch.diag_embed(d) @ vt  # p @ rot fits g
    scale = (sv * d).sum(-1) / (p ** 2).sum((1, 2)).clamp_min(1e-12)
    aligned = scale[:, None, None] * p @ rot + gt.double().mean(1, keepdim=True)
    return mean_joint_error_cm(aligned, gt.double()).to(pred.dtype)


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
