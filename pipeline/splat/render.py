"""The rasteriser seam: one call renders Gaussians for a batch of cameras with the chosen backend.

Backends: "gsplat" (CUDA kernels, on CUDA tensors), "cpu" (the C++ kernel, pipeline.splat.cpu),
"reference" (pure-torch tiles, the oracle) and "brute" (dense, for tiny scenes). "auto" picks gsplat
on CUDA when it is installed, the C++ kernel on the CPU, and the reference when the kernel cannot be
built (with a warning). All share gsplat 1.5.3's semantics, so their images agree.
"""

from __future__ import annotations

import functools
import importlib.util
import warnings
from dataclasses import dataclass

import torch
from torch import Tensor

from pipeline.splat import brute, cpu, reference
from pipeline.splat.constants import EPS2D, NEAR_PLANE
from pipeline.splat.sh import sh_colors, sh_degree

BACKENDS = ("auto", "gsplat", "cpu", "reference", "brute")


@dataclass(frozen=True)
class Rendered:
    """One batch of renders."""

    rgb: Tensor  # [C, H, W, 3], background composited
    alpha: Tensor  # [C, H, W, 1]
    depth: Tensor  # [C, H, W, 1] expected depth along the view axis (0 where alpha is 0)
    means2d: Tensor  # [C, N, 2] projected centres in pixels, in the graph (densification reads their gradient)
    radii: Tensor  # [C, N, 2] screen half-extents in pixels, 0 where culled


@functools.cache
def _cpu_kernel_ok() -> bool:
    try:
        cpu.load_kernel()
        return True
    except cpu.KernelUnavailable as err:
        warnings.warn(f"{err}; using the slower pure-torch reference rasteriser", stacklevel=3)
        return False


def resolve_backend(backend: str, device: torch.device) -> str:
    """The concrete backend that "auto" (or an explicit name) means on this device."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown rasteriser backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    if backend != "auto":
        return backend
    if device.type == "cuda":
        return "gsplat" if importlib.util.find_spec("gsplat") else "reference"
    return "cpu" if _cpu_kernel_ok() else "reference"


def render(means: Tensor, quats: Tensor, log_scales: Tensor, opacity_logits: Tensor, sh: Tensor, viewmats: Tensor,
           Ks: Tensor, width: int, height: int, background: Tensor | None = None,
           backend: str = "auto") -> Rendered:
    """Render Gaussians into every camera, differentiably w.r.t. every Gaussian parameter.

    means: Tensor,  # [N, 3] world
    quats: Tensor,  # [N, 4] w, x, y, z, unnormalised
    log_scales: Tensor,  # [N, 3]
    opacity_logits: Tensor,  # [N]
    sh: Tensor,  # [N, K, 3], K = (degree + 1)^2, degree 0 to 3
    viewmats: Tensor,  # [C, 4, 4] world-to-camera, OpenCV axes
    Ks: Tensor,  # [C, 3, 3] pixel intrinsics
    background: Tensor,  # [3] or None (black)
    """
    name = resolve_backend(backend, means.device)
    if name == "gsplat":
        feats, alpha, means2d, radii = _gsplat(means, quats, log_scales, opacity_logits, sh, viewmats, Ks, width,
                                               height)
    else:
        opac = torch.sigmoid(opacity_logits)
        projection, shading = (cpu.project, cpu.sh_colors) if name == "cpu" else (brute.project, sh_colors)
        means2d, conics, depths, valid = projection(means, quats, log_scales, viewmats, Ks, width, height)
        colors = torch.cat([shading(sh, means, viewmats), depths[..., None]], -1)
        radii = reference.screen_radii(means2d, conics, opac, valid, width, height)
        if name == "brute":
            feats, alpha, _ = brute.composite(means2d, conics, colors, opac, depths, valid, width, height)
        else:
            composite = cpu.composite if name == "cpu" else reference.composite
            feats, alpha = composite(means2d, conics, colors, opac, depths, radii, width, height)
    rgb = feats[..., :3] if background is None else feats[..., :3] + (1 - alpha) * background
    return Rendered(rgb=rgb, alpha=alpha, depth=feats[..., 3:4] / alpha.clamp_min(1e-10), means2d=means2d,
                    radii=radii)


def _gsplat(means: Tensor, quats: Tensor, log_scales: Tensor, opacity_logits: Tensor, sh: Tensor, viewmats: Tensor,
            Ks: Tensor, width: int, height: int) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """Accumulated RGB + depth [C, H, W, 4], alpha [C, H, W, 1], means2d and radii from gsplat's CUDA kernels."""
    from gsplat import rasterization

    out, alpha, meta = rasterization(means, quats, torch.exp(log_scales), torch.sigmoid(opacity_logits), sh, viewmats,
                                  Ks, width, height, sh_degree=sh_degree(sh), render_mode="RGB+D", packed=False,
                                  near_plane=NEAR_PLANE, eps2d=EPS2D, rasterize_mode="classic")
    radii = meta["radii"] if meta["radii"].dim() == 3 else meta["radii"][..., None].expand(-1, -1, 2)
    return out, alpha, meta["means2d"], radii
