"""View-dependent colours from real spherical harmonics of degree 0 to 3, as gsplat evaluates them."""

from __future__ import annotations

import torch
from torch import Tensor

from pipeline.splat.constants import SH_C0

C1 = 0.4886025119029199
C2 = (1.0925484305920792, -1.0925484305920792, 0.31539156525252005, -1.0925484305920792, 0.5462742152960396)
C3 = (-0.5900435899266435, 2.890611442640554, -0.4570457994644658, 0.3731763325901154, -0.4570457994644658,
      1.445305721320277, -0.5900435899266435)


def sh_basis(dirs: Tensor, degree: int) -> Tensor:  # [..., 3] unit -> [..., (degree + 1)^2]
    """The real SH basis of the 3DGS codebase (INRIA's eval_sh ordering and signs)."""
    x, y, z = dirs.unbind(-1)
    out = [torch.full_like(x, SH_C0)]
    if degree > 0:
        out += [-C1 * y, C1 * z, -C1 * x]
    if degree > 1:
        xx, yy, zz = x * x, y * y, z * z
        out += [C2[0] * x * y, C2[1] * y * z, C2[2] * (2 * zz - xx - yy), C2[3] * x * z, C2[4] * (xx - yy)]
    if degree > 2:
        out += [C3[0] * y * (3 * xx - yy), C3[1] * x * y * z, C3[2] * y * (4 * zz - xx - yy),
                C3[3] * z * (2 * zz - 3 * xx - 3 * yy), C3[4] * x * (4 * zz - xx - yy), C3[5] * z * (xx - yy),
                C3[6] * x * (xx - 3 * yy)]
    return torch.stack(out, -1)


def sh_degree(sh: Tensor) -> int:  # [N, K, 3]
    """The degree of a coefficient tensor, checking K is a square of 1 to 4."""
    degree = {1: 0, 4: 1, 9: 2, 16: 3}.get(sh.shape[-2])
    if degree is None or sh.dim() != 3 or sh.shape[-1] != 3:
        raise ValueError(f"sh must be [N, K, 3] with K in 1, 4, 9, 16; got {tuple(sh.shape)}")
    return degree


def camera_centres(viewmats: Tensor) -> Tensor:  # [C, 4, 4] world-to-camera -> [C, 3] world
    """The camera centres of world-to-camera matrices."""
    rot, trans = viewmats[:, :3, :3], viewmats[:, :3, 3]
    return -torch.einsum("cji,cj->ci", rot, trans)


def sh_colors(sh: Tensor, means: Tensor, viewmats: Tensor) -> Tensor:
    """Per-camera colours [C, N, 3]: SH at the direction from each camera centre, + 0.5, clamped at 0.

    sh: Tensor,  # [N, K, 3]
    means: Tensor,  # [N, 3] world
    viewmats: Tensor,  # [C, 4, 4] world-to-camera
    """
    degree = sh_degree(sh)
    if degree == 0:
        return torch.clamp_min(SH_C0 * sh[:, 0] + 0.5, 0.0).expand(viewmats.shape[0], -1, -1)
    dirs = torch.nn.functional.normalize(means[None] - camera_centres(viewmats)[:, None], dim=-1)
    basis = sh_basis(dirs, degree)  # [C, N, K]
    return torch.clamp_min(torch.einsum("cnk,nkd->cnd", basis, sh) + 0.5, 0.0)
