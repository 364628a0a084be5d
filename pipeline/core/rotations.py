"""Every rotation conversion of the project, in torch, batched over leading dimensions.

Conventions: matrices rotate column vectors (v' = R v) and compose right to left; axis-angle vectors are the
unit axis times the angle in radians (MANO's and the tables' convention); quaternions are w, x, y, z (gsplat's
and the INRIA PLY's order), unnormalised where a splat stores them; the 6D representation is the first two
*columns* of the matrix (Zhou et al.), the transpose of pytorch3d's rows, so a pytorch3d 6D vector of R is this
module's 6D vector of R^T.
"""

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


def quat_to_rotmat(quats: Tensor) -> Tensor:  # [N, 4] w, x, y, z, unnormalised -> [N, 3, 3]
    """Rotation matrices of quaternions, normalised first (gsplat's quat_to_rotmat)."""
    w, x, y, z = (quats / quats.norm(dim=-1, keepdim=True)).unbind(-1)
    return torch.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1).reshape(-1, 3, 3)


def matrix_to_quaternion(matrix: Tensor) -> Tensor:  # [..., 3, 3] -> [..., 4] w, x, y, z with w >= 0
    """Unit quaternions of rotation matrices, from the best-conditioned of the four closed forms."""
    m = matrix
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    # 4 q_i^2 for i = w, x, y, z; the largest one is divided by (numerically safe, gradients finite)
    sq = torch.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], -1)
    root = torch.sqrt(torch.clamp(sq, min=1e-12))  # 2 |q_i|
    d21, d02, d10 = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    s21, s02, s10 = m[..., 2, 1] + m[..., 1, 2], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 0] + m[..., 0, 1]
    candidates = torch.stack([
        torch.stack([root[..., 0] ** 2, d21, d02, d10], -1) / (2 * root[..., 0:1]),
        torch.stack([d21, root[..., 1] ** 2, s10, s02], -1) / (2 * root[..., 1:2]),
        torch.stack([d02, s10, root[..., 2] ** 2, s21], -1) / (2 * root[..., 2:3]),
        torch.stack([d10, s02, s21, root[..., 3] ** 2], -1) / (2 * root[..., 3:4]),
    ], -2)  # [..., 4, 4], row i computed from q_i
    best = sq.argmax(-1, keepdim=True)[..., None].expand(*sq.shape[:-1], 1, 4)
    q = torch.gather(candidates, -2, best).squeeze(-2)
    return q * torch.where(q[..., :1] < 0, -1.0, 1.0)


def quaternion_multiply(a: Tensor, b: Tensor) -> Tensor:  # [..., 4] w x y z, broadcast -> [..., 4]
    """The Hamilton product a b (the rotation b, then a)."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], -1)


def rotation_6d_to_matrix(d6: Tensor) -> Tensor:  # [..., 6] -> [..., 3, 3]
    """Zhou et al.'s continuous representation: two columns, orthonormalised by Gram-Schmidt (pytorch3d takes
    rows)."""
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = torch.nn.functional.normalize(a1, dim=-1)
    b2 = torch.nn.functional.normalize(a2 - (b1 * a2).sum(-1, keepdim=True) * b1, dim=-1)
    return torch.stack([b1, b2, torch.linalg.cross(b1, b2)], -1)


def matrix_to_rotation_6d(matrix: Tensor) -> Tensor:  # [..., 3, 3] -> [..., 6]
    """The first two columns of rotation matrices, the inverse of rotation_6d_to_matrix."""
    return torch.cat([matrix[..., :, 0], matrix[..., :, 1]], -1)


def matrix_to_axis_angle(matrix: Tensor) -> Tensor:  # [..., 3, 3] -> [..., 3]
    """Axis-angle vectors (angle in [0, pi]) of rotation matrices, through unit quaternions."""
    q = matrix_to_quaternion(matrix)
    sin_half = q[..., 1:].norm(dim=-1, keepdim=True)
    angle = 2 * torch.atan2(sin_half, q[..., :1])
    scale = torch.where(sin_half > 1e-8, angle / sin_half.clamp_min(1e-12), torch.full_like(angle, 2.0))
    return q[..., 1:] * scale
