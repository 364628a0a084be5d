"""gsplat 1.5.3's pure-torch rasteriser, as installed, on the CPU: the fixed peer of bench_rasterizer.

gsplat.rendering._rasterization is gsplat's autograd-only rasteriser: gsplat's torch projection, spherical harmonics
and compositing (gsplat/cuda/_torch_impl.py) with nerfacc's transmittance and accumulation. Four of the pieces it
calls are CUDA-only or test-only; `cpu_ports()` swaps in CPU ports of them, each kept to its CUDA original's
semantics and none differentiable (they only find indices, as the originals do):
- `isect_tiles`: every (image, tile, Gaussian) the Gaussian's screen rectangle touches, with its depth key, as
  gsplat's `_isect_tiles` (a Python loop per Gaussian) computes, vectorised;
- `rasterize_to_indices_in_range`: the (Gaussian, pixel) pairs that composite, front to back per pixel (gsplat's
  RasterizeToIndices3DGS.cu), in its output order;
- nerfacc's `pack_info` and packed exclusive product (its scan.cu), forward and backward.
`isect_offset_encode` and `spherical_harmonics` are gsplat's own torch versions.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

import torch
from torch import Tensor

from pipeline.splat.constants import ALPHA_MAX, ALPHA_MIN, T_MIN


@torch.no_grad()
def isect_tiles(means2d: Tensor,  # [..., N, 2]
                radii: Tensor,  # [..., N, 2] int
                depths: Tensor,  # [..., N]
                tile_size: int, tile_width: int, tile_height: int, sort: bool = True, packed: bool = False,
                n_images: int | None = None, image_ids: Tensor | None = None,
                gaussian_ids: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor]:
    """Tiles per Gaussian [..., N], the sorted keys (image, tile, depth bits) [M] and flat Gaussian ids [M]."""
    if packed:
        raise NotImplementedError("the peer runs gsplat's unpacked path only")
    image_dims, n = means2d.shape[:-2], means2d.shape[-2]
    images = math.prod(image_dims)
    means2d, radii, depths = means2d.reshape(images * n, 2), radii.reshape(images * n, 2), depths.reshape(-1)
    lo = torch.floor(means2d / tile_size - radii / tile_size).int()
    hi = torch.ceil(means2d / tile_size + radii / tile_size).int()
    limits = torch.tensor([tile_width, tile_height], dtype=torch.int32)
    lo, hi = torch.minimum(lo.clamp(min=0), limits), torch.minimum(hi.clamp(min=0), limits)
    extent = hi - lo  # [I N, 2]
    counts = extent.prod(-1) * (radii > 0).all(-1)
    flat = torch.repeat_interleave(torch.arange(images * n), counts)
    within = torch.arange(len(flat)) - torch.repeat_interleave(torch.cumsum(counts, 0) - counts, counts)
    x = lo[flat, 0] + within % extent[flat, 0]
    y = lo[flat, 1] + within // extent[flat, 0]
    tile_bits = (tile_width * tile_height).bit_length()
    key_hi = ((flat // n) << tile_bits) | (y * tile_width + x).long()
    key = (key_hi << 32) | (depths.view(torch.int32)[flat].long() & 0xFFFFFFFF)
    if sort:
        key, order = torch.sort(key)
        flat = flat[order]
    return counts.reshape(image_dims + (n,)).int(), key, flat.int()


@torch.no_grad()
def rasterize_to_indices_in_range(range_start: int, range_end: int,
                                  transmittances: Tensor,  # [..., H, W]
                                  means2d: Tensor,  # [..., N, 2]
                                  conics: Tensor,  # [..., N, 3]
                                  opacities: Tensor,  # [..., N]
                                  image_width: int, image_height: int, tile_size: int,
                                  isect_offsets: Tensor,  # [..., tile_height, tile_width]
                                  flatten_ids: Tensor,  # [n_isects]
                                  ) -> tuple[Tensor, Tensor, Tensor]:
    """Gaussian ids [M], pixel ids [M] and image ids [M] of the pairs that composite in batches
    [range_start, range_end) of each tile's list, grouped by pixel, front to back within a pixel."""
    n = means2d.shape[-2]
    tiles_y, tiles_x = isect_offsets.shape[-2:]
    starts = isect_offsets.reshape(-1).long()
    ends = torch.cat([starts[1:], torch.tensor([len(flatten_ids)])])
    means2d, conics, opacities = means2d.reshape(-1, 2), conics.reshape(-1, 3), opacities.reshape(-1)
    trans = transmittances.reshape(-1)
    block = tile_size * tile_size
    gauss, pixels = [], []
    for t in range(len(starts)):
        first = int(starts[t]) + block * range_start
        last = min(int(ends[t]), int(starts[t]) + block * range_end)
        if first >= last:
            continue
        image, tile = divmod(t, tiles_y * tiles_x)
        ty, tx = divmod(tile, tiles_x)
        rows = torch.arange(ty * tile_size, min((ty + 1) * tile_size, image_height))
        cols = torch.arange(tx * tile_size, min((tx + 1) * tile_size, image_width))
        pix = (rows[:, None] * image_width + cols[None, :]).reshape(-1) + image * image_height * image_width
        ids = flatten_ids[first:last].long()
        centre = torch.stack([cols[None, :].expand(len(rows), -1), rows[:, None].expand(-1, len(cols))], -1)
        pairs = _composited(centre.reshape(-1, 1, 2) + 0.5, means2d[ids], conics[ids], opacities[ids], trans[pix])
        p, g = pairs.nonzero(as_tuple=True)
        gauss.append(ids[g] % n)
        pixels.append(pix[p])
    if not gauss:
        return (torch.zeros(0, dtype=torch.long),) * 3
    gauss, pixels = torch.cat(gauss), torch.cat(pixels)
    pixels, order = torch.sort(pixels, stable=True)
    return gauss[order], pixels % (image_width * image_height), pixels // (image_width * image_height)


def _composited(pixels: Tensor,  # [P, 1, 2] pixel centres
                means2d: Tensor,  # [G, 2]
                conics: Tensor,  # [G, 3]
                opacities: Tensor,  # [G]
                trans: Tensor,  # [P] transmittance before the batch
                ) -> Tensor:  # -> [P, G] bool
    """Which (pixel, Gaussian) pairs composite: alpha at least 1/255 and the pixel not yet done."""
    dx, dy = (means2d - pixels).unbind(-1)
    sigma = 0.5 * (conics[:, 0] * dx * dx + conics[:, 2] * dy * dy) + conics[:, 1] * dx * dy
    alpha = torch.clamp_max(opacities * torch.exp(-sigma), ALPHA_MAX)
    hit = (sigma >= 0) & (alpha >= ALPHA_MIN)
    after = trans[:, None] * torch.cumprod(torch.where(hit, 1 - alpha, torch.ones_like(alpha)), 1)
    return hit & (after > T_MIN)


@torch.no_grad()
def pack_info(ray_indices: Tensor, n_rays: int | None = None) -> Tensor:  # -> [n_rays, 2] start, count
    """nerfacc's pack_info on any device: each ray's first sample and sample count."""
    n_rays = int(ray_indices.max()) + 1 if n_rays is None else n_rays
    counts = torch.bincount(ray_indices.long(), minlength=n_rays)
    return torch.stack([torch.cumsum(counts, 0) - counts, counts], -1)


def _segments(chunk_starts: Tensor, chunk_cnts: Tensor) -> tuple[Tensor, Tensor, int]:
    """Each sample's chunk [S] and place in it [S], and the longest chunk, for chunks laid end to end."""
    chunk = torch.repeat_interleave(torch.arange(len(chunk_cnts)), chunk_cnts)
    place = torch.arange(len(chunk)) - chunk_starts[chunk]
    return chunk, place, int(chunk_cnts.max()) if len(chunk_cnts) else 0


class ExclusiveProdCPU:
    """nerfacc's exclusive_prod_forward/backward (scan.cu) on the CPU, per chunk of a flattened tensor."""

    @staticmethod
    def exclusive_prod_forward(chunk_starts: Tensor, chunk_cnts: Tensor, inputs: Tensor) -> Tensor:
        """Per chunk, the product of the inputs before each one [S]."""
        chunk, place, longest = _segments(chunk_starts, chunk_cnts)
        padded = torch.ones(len(chunk_cnts), longest + 1, dtype=inputs.dtype)
        padded[chunk, place + 1] = inputs
        return torch.cumprod(padded, 1)[chunk, place]

    @staticmethod
    def exclusive_prod_backward(chunk_starts: Tensor, chunk_cnts: Tensor, inputs: Tensor, outputs: Tensor,
                                grad_outputs: Tensor) -> Tensor:
        """Per chunk, the sum of grad x output after each sample, over its input (clamped at 1e-10) [S]."""
        chunk, place, longest = _segments(chunk_starts, chunk_cnts)
        padded = torch.zeros(len(chunk_cnts), longest + 1, dtype=inputs.dtype)
        padded[chunk, place] = grad_outputs * outputs
        after = torch.flip(torch.cumsum(torch.flip(padded, [1]), 1), [1])[:, 1:]
        return after[chunk, place] / inputs.clamp_min(1e-10)


@contextlib.contextmanager
def cpu_ports() -> Iterator[None]:
    """gsplat's and nerfacc's CUDA-only pieces replaced by the CPU ports above while the context is open."""
    import gsplat.cuda._torch_impl as torch_impl
    import gsplat.cuda._wrapper as wrapper
    import gsplat.rendering as rendering
    import nerfacc.scan
    import nerfacc.volrend

    swaps = [(rendering, "isect_tiles", isect_tiles),
             (rendering, "isect_offset_encode", torch_impl._isect_offset_encode),
             (rendering, "spherical_harmonics",
              lambda degree, dirs, coeffs, masks=None: torch_impl._spherical_harmonics(degree, dirs, coeffs)),
             (wrapper, "rasterize_to_indices_in_range", rasterize_to_indices_in_range),
             (nerfacc.volrend, "pack_info", pack_info), (nerfacc.scan, "_C", ExclusiveProdCPU)]
    saved = [(module, name, getattr(module, name)) for module, name, _ in swaps]
    try:
        for module, name, port in swaps:
            setattr(module, name, port)
        yield
    finally:
        for module, name, original in saved:
            setattr(module, name, original)


def render(means: Tensor, quats: Tensor, log_scales: Tensor, opacity_logits: Tensor, sh: Tensor, viewmats: Tensor,
           Ks: Tensor, width: int, height: int) -> tuple[Tensor, Tensor]:  # -> [C, H, W, 4] RGB + depth, [C, H, W, 1]
    """gsplat's torch rasterisation of the scene, colours and expected depth as the kernel composites them; its
    forward and its backward run inside cpu_ports().

    means: Tensor,  # [N, 3]
    quats: Tensor,  # [N, 4]
    log_scales: Tensor,  # [N, 3]
    opacity_logits: Tensor,  # [N]
    sh: Tensor,  # [N, K, 3]
    viewmats: Tensor,  # [C, 4, 4]
    Ks: Tensor,  # [C, 3, 3]
    """
    import gsplat.rendering

    degree = math.isqrt(sh.shape[1]) - 1
    out, alpha, _ = gsplat.rendering._rasterization(
        means, quats, torch.exp(log_scales), torch.sigmoid(opacity_logits), sh, viewmats, Ks, width, height,
        sh_degree=degree, render_mode="RGB+ED")
    return out, alpha
