"""Grasp energy terms on batched hand geometry (pure functions of tensors, metres)."""

from __future__ import annotations

import torch
from torch import Tensor


def digit_contacts(dist: Tensor, points: Tensor, normals: Tensor, tau: float = 0.001) -> tuple[Tensor, Tensor,
                                                                                                Tensor]:
    """Soft-nearest contact of each digit: distance [B, D], point [B, D, 3] and normal [B, D, 3].

    dist: Tensor,  # [B, D, K] signed distances of each digit's K vertices
    points: Tensor,  # [B, D, K, 3]
    normals: Tensor,  # [B, D, K, 3] outward surface normals at their closest points
    """
    weight = torch.softmax(-dist / tau, dim=-1)
    soft_dist = (weight * dist).sum(-1)  # a weighted mean, never below the nearest vertex's distance
    point = (weight[..., None] * points).sum(-2)
    normal = (weight[..., None] * normals).sum(-2)
    return soft_dist, point, normal / normal.norm(dim=-1, keepdim=True).clamp_min(1e-9)


def engaged(digit_dist: Tensor, reach: float = 0.005) -> Tensor:  # [B, D] -> [B, D]
    """How much each digit takes part in the grasp (1 touching, falling off with distance); no gradient."""
    return torch.exp(-torch.relu(digit_dist.detach()) / reach)


def contact(digit_dist: Tensor, weights: Tensor) -> Tensor:  # [B, D], [D] -> [B]
    """Digits pulled onto the surface: weighted distance in centimetres."""
    return (digit_dist.abs() * weights).sum(-1) / 0.01


def penetration(vert_dist: Tensor) -> Tensor:  # [B, V] -> [B]
    """Depth of hand vertices inside the object, in millimetres, summed (and squared for deep ones)."""
    depth = torch.relu(-vert_dist) / 0.001
    return (depth + depth.square()).sum(-1)


def wrench_residual(points: Tensor, normals: Tensor, weights: Tensor, scale: float) -> Tensor:
    """Net force and torque of unit inward pushes at the contacts: small for opposing, balanced contacts.

    points: Tensor,  # [B, D, 3] contact positions
    normals: Tensor,  # [B, D, 3] outward surface normals there
    weights: Tensor,  # [D]
    """
    push = -normals * weights[..., None]
    force = push.sum(1)
    lever = (points - points.mean(1, keepdim=True)) / scale
    torque = torch.cross(lever, push, dim=-1).sum(1)
    return force.square().sum(-1) + torque.square().sum(-1)


def guide(pads: Tensor, thumb_goal: Tensor, fingers_goal: Tensor) -> Tensor:
    """Squared centimetres from the thumb pad and the index-middle midpoint to their landing points.

    pads: Tensor,  # [B, 5, 3] pad positions, thumb first
    thumb_goal: Tensor,  # [B, 3]
    fingers_goal: Tensor,  # [B, 3]
    """
    fingers = 0.5 * (pads[:, 1] + pads[:, 2])
    return ((pads[:, 0] - thumb_goal).square().sum(-1) + (fingers - fingers_goal).square().sum(-1)) / 0.01**2


def below_table(verts: Tensor, table_z: float) -> Tensor:  # [B, V, 3] -> [B]
    """Millimetres of hand below the table plane, summed."""
    return (torch.relu(table_z - verts[..., 2]) / 0.001).sum(-1)


def self_collision(keypoints: Tensor, digit_of: Tensor, min_gap: float = 0.014) -> Tensor:
    """Keypoints of different digits closer than min_gap, in centimetres.

    keypoints: Tensor,  # [B, K, 3] joints and tips of the five digits (no knuckles)
    digit_of: Tensor,  # [K] digit index of each keypoint
    """
    dist = torch.cdist(keypoints, keypoints)
    other = (digit_of[:, None] != digit_of[None, :]).to(dist.dtype)
    return (torch.relu(min_gap - dist) * other).sum((-1, -2)) / 0.01 / 2


def pose_prior(angles: Tensor, relaxed: Tensor) -> Tensor:  # [B, 15, 3], [15, 3] -> [B]
    """Squared distance (radians) from a relaxed hand, keeping poses natural."""
    return (angles - relaxed).square().sum((-1, -2))
