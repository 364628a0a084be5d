"""The pure-torch tiled 3DGS rasteriser: the same semantics as brute.py, memory bounded per tile.

Each Gaussian is binned into the 16 x 16 pixel tiles its opacity-aware screen radius touches (as
gsplat does: the extent where o * exp(-sigma) reaches 1/255, at most 3 sigma of the wider axis);
every tile composites only its own Gaussians, so memory is tiles x (Gaussians per tile x pixels
per tile) rather than Gaussians x pixels. Differentiable through autograd.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from pipeline.splat.brute import ALPHA_MIN, project, rasterize

TILE = 16


def screen_radii(conics: Tensor, opacities: Tensor, valid: Tensor) -> Tensor:  # -> [C, N] pixels, 0 if culled
    """Pixel radius beyond which a Gaussian's alpha is under 1/255 (and beyond 3 sigma)."""
    a, b, c = conics.detach().unbind(-1)
    det = a * c - b * b
    cov_a, cov_b, cov_c = c / det, -b / det, a / det  # back to the 2D covariance
    mid = 0.5 * (cov_a + cov_c)
    largest = mid + torch.sqrt(torch.clamp(mid * mid - (cov_a * cov_c - cov_b * cov_b), min=0.1))
    extent = torch.sqrt(2 * torch.log(torch.clamp(opacities.detach() / ALPHA_MIN, min=1.0)))
    radius = torch.ceil(torch.minimum(extent, torch.tensor(3.0, dtype=conics.dtype)) * torch.sqrt(largest))
    return torch.where(valid & (opacities.detach() >= ALPHA_MIN), radius, torch.zeros_like(radius))


def render(means: Tensor, quats: Tensor, log_scales: Tensor, opacities: Tensor, colors: Tensor, viewmats: Tensor,
           Ks: Tensor, width: int, height: int, background: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor]:
    """RGB [C, H, W, 3], alpha [C, H, W, 1], expected depth [C, H, W, 1] (opacities in [0, 1], colors [N, 3])."""
    means2d, conics, depths, valid = project(means, quats, log_scales, viewmats, Ks, width, height)
    radii = screen_radii(conics, opacities, valid)
    out_rgb, out_alpha, out_depth = [], [], []
    for cam in range(viewmats.shape[0]):
        rgb = torch.zeros(height, width, 3, dtype=means.dtype)
        alpha = torch.zeros(height, width, 1, dtype=means.dtype)
        depth = torch.zeros(height, width, 1, dtype=means.dtype)
        centre, r = means2d[cam].detach(), radii[cam]
        for ty in range(math.ceil(height / TILE)):
            for tx in range(math.ceil(width / TILE)):
                x0, y0 = tx * TILE, ty * TILE
                x1, y1 = min(width, x0 + TILE), min(height, y0 + TILE)
                hit = ((r > 0) & (centre[:, 0] + r > x0) & (centre[:, 0] - r < x1)
                       & (centre[:, 1] + r > y0) & (centre[:, 1] - r < y1)).nonzero().squeeze(1)
                if len(hit) == 0:
                    continue
                shift = torch.tensor([x0, y0], dtype=means.dtype)
                tile = rasterize((means2d[cam, hit] - shift)[None], conics[cam, hit][None], colors[hit],
                                 opacities[hit], depths[cam, hit][None], valid[cam, hit][None], x1 - x0, y1 - y0)
                rgb = _paste(rgb, tile[0][0], y0, x0)
                alpha = _paste(alpha, tile[1][0], y0, x0)
                depth = _paste(depth, tile[2][0], y0, x0)
        if background is not None:
            rgb = rgb + (1 - alpha) * background
        out_rgb.append(rgb), out_alpha.append(alpha), out_depth.append(depth)
    return torch.stack(out_rgb), torch.stack(out_alpha), torch.stack(out_depth)


def _paste(canvas: Tensor, patch: Tensor, y0: int, x0: int) -> Tensor:
    """canvas with patch written at (y0, x0), differentiably."""
    pad = (0, 0, x0, canvas.shape[1] - x0 - patch.shape[1], y0, canvas.shape[0] - y0 - patch.shape[0])
    return canvas + torch.nn.functional.pad(patch, pad)
