"""A dense, differentiable 3DGS rasteriser in torch with gsplat 1.5.3's semantics, for tiny scenes.

The torch twin of gsplat's reference implementation (gsplat/cuda/_torch_impl.py): project mirrors its
_fully_fused_projection (and is mirrored by cpu.project), composite its _rasterize_to_pixels (mirrored, tile by
tile, by reference.composite and cpu.composite). Every pixel is composited against every Gaussian (memory grows as
cameras x Gaussians x pixels), so it serves as the test oracle (in float64) for faster backends. Semantics follow
gsplat's kernels (the constants are in constants.py):
EWA projection with the Jacobian's view-space x/y clamped 30% beyond the image edges,
eps2d = 0.3 added to the 2D covariance, pixel centres at +0.5, alpha = min(0.999, o exp(-sigma))
skipped below 1/255, front-to-back by view depth, and a pixel stops before the Gaussian that would
take its transmittance to 1e-4 or below. Gaussians nearer than near_plane are culled.
"""

from __future__ import annotations

import torch
from torch import Tensor

from pipeline.core.rotations import quat_to_rotmat
from pipeline.splat.constants import ALPHA_MAX, ALPHA_MIN, EPS2D, FOV_CLAMP, NEAR_PLANE, T_MIN


def project(means: Tensor, quats: Tensor, log_scales: Tensor, viewmats: Tensor, Ks: Tensor, width: int, height: int,
            eps2d: float = EPS2D, near_plane: float = NEAR_PLANE) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """Screen means [C, N, 2], conics [C, N, 3] (a, b, c of the inverse covariance), depths [C, N], valid [C, N].

    means: Tensor,  # [N, 3] world
    viewmats: Tensor,  # [C, 4, 4] world-to-camera, OpenCV axes
    Ks: Tensor,  # [C, 3, 3]
    """
    rot = quat_to_rotmat(quats)
    m = rot * torch.exp(log_scales)[:, None, :]
    cov3d = m @ m.transpose(-1, -2)  # [N, 3, 3]
    w2c_r, w2c_t = viewmats[:, :3, :3], viewmats[:, :3, 3]
    cam = torch.einsum("cij,nj->cni", w2c_r, means) + w2c_t[:, None]  # [C, N, 3]
    fx, fy, cx, cy = Ks[:, 0, 0, None], Ks[:, 1, 1, None], Ks[:, 0, 2, None], Ks[:, 1, 2, None]
    tz = cam[..., 2]
    safe_z = torch.where(tz > near_plane, tz, torch.ones_like(tz))
    tan_x, tan_y = 0.5 * width / fx, 0.5 * height / fy
    lo_x, hi_x = -(cx / fx + FOV_CLAMP * tan_x), (width - cx) / fx + FOV_CLAMP * tan_x
    lo_y, hi_y = -(cy / fy + FOV_CLAMP * tan_y), (height - cy) / fy + FOV_CLAMP * tan_y
    tx = safe_z * torch.clamp(cam[..., 0] / safe_z, lo_x, hi_x)
    ty = safe_z * torch.clamp(cam[..., 1] / safe_z, lo_y, hi_y)
    zero = torch.zeros_like(tz)
    jac = torch.stack([fx / safe_z, zero, -fx * tx / safe_z**2, zero, fy / safe_z, -fy * ty / safe_z**2],
                      -1).reshape(*tz.shape, 2, 3)
    cov_cam = w2c_r[:, None] @ cov3d[None] @ w2c_r[:, None].transpose(-1, -2)
    cov2d = jac @ cov_cam @ jac.transpose(-1, -2) + eps2d * torch.eye(2, dtype=means.dtype)
    a, b, c = cov2d[..., 0, 0], cov2d[..., 0, 1], cov2d[..., 1, 1]
    det = a * c - b * b
    conics = torch.stack([c / det, -b / det, a / det], -1)
    means2d = torch.stack([fx * cam[..., 0] / safe_z + cx, fy * cam[..., 1] / safe_z + cy], -1)
    return means2d, conics, tz, (tz > near_plane) & (det > 0)


def composite(means2d: Tensor, conics: Tensor, colors: Tensor, opacities: Tensor, depths: Tensor, valid: Tensor,
              width: int, height: int, background: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor]:
    """Features [C, H, W, D], alpha [C, H, W, 1] and expected depth [C, H, W, 1] by dense compositing of every
    Gaussian marked valid at every pixel.

    colors: Tensor,  # [C, N, D] or [N, D], RGB or any features
    opacities: Tensor,  # [N] in [0, 1]
    """
    order = torch.argsort(depths.detach(), dim=-1, stable=True)  # front to back, per camera
    take = lambda t: torch.gather(t, 1, order.reshape(*order.shape, *[1] * (t.dim() - 2)).expand_as(t))  # noqa
    colors = colors.expand(depths.shape[0], *colors.shape[-2:]) if colors.dim() == 2 else colors
    means2d, conics, colors, depths = take(means2d), take(conics), take(colors), take(depths)
    opac, valid = torch.gather(opacities.expand_as(depths), 1, order), torch.gather(valid, 1, order)
    ys, xs = torch.meshgrid(torch.arange(height, dtype=means2d.dtype) + 0.5,
                            torch.arange(width, dtype=means2d.dtype) + 0.5, indexing="ij")
    dx = xs.reshape(1, 1, -1) - means2d[..., 0:1]  # [C, N, P]
    dy = ys.reshape(1, 1, -1) - means2d[..., 1:2]
    sigma = 0.5 * (conics[..., 0:1] * dx * dx + conics[..., 2:3] * dy * dy) + conics[..., 1:2] * dx * dy
    alpha = torch.clamp(opac[..., None] * torch.exp(-sigma), max=ALPHA_MAX)
    alpha = torch.where((sigma >= 0) & (alpha >= ALPHA_MIN) & valid[..., None], alpha, torch.zeros_like(alpha))
    before = torch.cumprod(torch.cat([torch.ones_like(alpha[:, :1]), 1 - alpha[:, :-1]], 1), 1)
    weight = alpha * before * (before * (1 - alpha) > T_MIN)  # transmittance stays above T_MIN
    rgb = torch.einsum("cnp,cnk->cpk", weight, colors)
    acc = weight.sum(1)[..., None]
    depth = torch.einsum("cnp,cn->cp", weight, depths)[..., None]
    if background is not None:
        rgb = rgb + (1 - acc) * background
    shape = (depths.shape[0], height, width)
    return rgb.reshape(*shape, -1), acc.reshape(*shape, 1), (depth / acc.clamp_min(1e-10)).reshape(*shape, 1)

