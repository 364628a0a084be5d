"""The pure-torch tiled 3DGS compositor: the test oracle for the fast backends, memory bounded per tile.

composite is the twin of cpu.composite (the C++ kernel, same arguments) and the tiled form of brute.composite;
screen_radii mirrors gsplat's radius computation in its projection (gsplat/cuda/_torch_impl.py).

Each Gaussian is binned into the 16 x 16 pixel tiles its screen rectangle touches, as gsplat 1.5.3
does: half-widths ceil(k sqrt(cov_xx)) and ceil(k sqrt(cov_yy)) with k = min(3.33, sqrt(2 ln(255 o))),
so alpha is under 1/255 outside the rectangle unless k is capped; Gaussians with o < 1/255 or whose
rectangle misses the image are culled. Every tile composites only its own Gaussians with brute.py's
dense compositing, so memory is tiles x (Gaussians per tile x pixels per tile), not Gaussians x
pixels. Differentiable through autograd.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from pipeline.splat import brute
from pipeline.splat.constants import ALPHA_MIN, EXTEND, TILE


def screen_radii(means2d: Tensor, conics: Tensor, opacities: Tensor, valid: Tensor, width: int,
                 height: int) -> Tensor:  # -> [C, N, 2] pixels, 0 if culled
    """gsplat's opacity-aware per-axis pixel radii, zero for Gaussians culled or off the image."""
    a, b, c = conics.detach().unbind(-1)
    det = a * c - b * b
    opac = opacities.detach().expand_as(a)
    extend = torch.sqrt(2 * torch.log(torch.clamp(opac / ALPHA_MIN, min=1.0))).clamp(max=EXTEND)
    radii = torch.ceil(extend[..., None] * torch.sqrt(torch.stack([c / det, a / det], -1)))
    centre = means2d.detach()
    inside = ((centre[..., 0] + radii[..., 0] > 0) & (centre[..., 0] - radii[..., 0] < width)
              & (centre[..., 1] + radii[..., 1] > 0) & (centre[..., 1] - radii[..., 1] < height))
    keep = valid & (opac >= ALPHA_MIN) & inside & (radii > 0).all(-1)
    return torch.where(keep[..., None], radii, torch.zeros_like(radii))


def composite(means2d: Tensor, conics: Tensor, colors: Tensor, opacities: Tensor, depths: Tensor, radii: Tensor,
              width: int, height: int) -> tuple[Tensor, Tensor]:
    """Features [C, H, W, D] and alpha [C, H, W, 1], tile by tile, without background.

    means2d: Tensor,  # [C, N, 2]
    conics: Tensor,  # [C, N, 3]
    colors: Tensor,  # [C, N, D]
    opacities: Tensor,  # [N] in [0, 1]
    depths: Tensor,  # [C, N]
    radii: Tensor,  # [C, N, 2] from screen_radii
    """
    out, out_alpha = [], []
    for cam in range(means2d.shape[0]):
        feats = torch.zeros(height, width, colors.shape[-1], dtype=means2d.dtype)
        alpha = torch.zeros(height, width, 1, dtype=means2d.dtype)
        centre, r = means2d[cam].detach(), radii[cam]
        for ty in range(math.ceil(height / TILE)):
            for tx in range(math.ceil(width / TILE)):
                x0, y0 = tx * TILE, ty * TILE
                hit = ((r[:, 0] > 0) & (torch.floor((centre[:, 0] - r[:, 0]) / TILE) <= tx)
                       & (torch.ceil((centre[:, 0] + r[:, 0]) / TILE) > tx)
                       & (torch.floor((centre[:, 1] - r[:, 1]) / TILE) <= ty)
                       & (torch.ceil((centre[:, 1] + r[:, 1]) / TILE) > ty)).nonzero().squeeze(1)
                if len(hit) == 0:
                    continue
                shift = torch.tensor([x0, y0], dtype=means2d.dtype)
                x1, y1 = min(width, x0 + TILE), min(height, y0 + TILE)
                tile = _tile(means2d[cam, hit] - shift, conics[cam, hit], colors[cam, hit], opacities[hit],
                             depths[cam, hit], x1 - x0, y1 - y0)
                feats = _paste(feats, tile[0], y0, x0)
                alpha = _paste(alpha, tile[1], y0, x0)
        out.append(feats), out_alpha.append(alpha)
    return torch.stack(out), torch.stack(out_alpha)


def _tile(means2d: Tensor, conics: Tensor, colors: Tensor, opacities: Tensor, depths: Tensor, width: int,
          height: int) -> tuple[Tensor, Tensor]:
    """One tile's features [h, w, D] and alpha [h, w, 1] by dense compositing."""
    valid = torch.ones_like(depths, dtype=torch.bool)[None]
    feats, alpha, _ = brute.composite(means2d[None], conics[None], colors[None], opacities, depths[None], valid, width,
                                height)
    return feats[0], alpha[0]


def _paste(canvas: Tensor, patch: Tensor, y0: int, x0: int) -> Tensor:
    """canvas with patch written at (y0, x0), differentiably."""
    pad = (0, 0, x0, canvas.shape[1] - x0 - patch.shape[1], y0, canvas.shape[0] - y0 - patch.shape[0])
    return canvas + torch.nn.functional.pad(patch, pad)
