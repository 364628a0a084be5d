"""The C++ CPU kernels (projection, SH colours and compositing): built on first use by torch's extension builder,
cached, wrapped for autograd.

The sources (csrc/project.cpp, csrc/sh.cpp, csrc/rasterize.cpp) are compiled with g++ and OpenMP through ninja the
first time they are needed and cached under $TORCH_EXTENSIONS_DIR (default ~/.cache/torch_extensions), in a folder
named by the sources' content and the torch installation they build against, by the path this process imported it
from: every checkout of the same kernel that reaches one environment by one path shares one build, and a changed
source, another torch or another path to it (a symlinked .venv) builds its own. ninja rebuilds whenever the compile
command changes, and the command names torch's headers by that path, so two paths sharing one folder would rebuild
it for each in turn. It registers torch ops under torch.ops.grasplat_splat.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import torch
from torch import Tensor

from pipeline.core import atomic
from pipeline.splat import brute, sh
from pipeline.splat.constants import EPS2D, NEAR_PLANE

SOURCES = [Path(__file__).parent / "csrc" / name for name in ("project.cpp", "sh.cpp", "rasterize.cpp")]


class KernelUnavailable(RuntimeError):
    """The C++ kernel could not be built here (no compiler, no ninja), with the reason."""


@functools.cache
def load_kernel() -> None:
    """Build (once per source version) and load the kernel's torch ops."""
    try:
        import ninja  # the pip package ships the binary; torch looks for it on PATH

        os.environ["PATH"] = ninja.BIN_DIR + os.pathsep + os.environ.get("PATH", "")
        from torch.utils import cpp_extension

        folder = build_folder()
        cpp_extension.load(name="grasplat_splat_cpu", sources=[str(folder / path.name) for path in SOURCES],
                           extra_cflags=["-O3", "-fopenmp"], extra_ldflags=["-fopenmp"], is_python_module=False,
                           build_directory=str(folder), verbose=False)
    except (ImportError, OSError, RuntimeError) as err:
        raise KernelUnavailable(f"cannot build the C++ kernels (needs g++ and the ninja package): {err}") from err


def build_folder() -> Path:
    """The build folder of these sources' content and this torch installation (by the path it was imported from),
    holding a copy of the sources."""
    torch_install = f"{torch.__version__} {Path(torch.__file__).parent}".encode()
    digest = hashlib.sha256(b"".join(path.read_bytes() for path in SOURCES) + torch_install).hexdigest()[:16]
    root = Path(os.environ.get("TORCH_EXTENSIONS_DIR") or Path.home() / ".cache" / "torch_extensions")
    folder = root / f"grasplat_splat_cpu-{digest}"
    for path in SOURCES:
        if not (folder / path.name).is_file():
            atomic.write_bytes(folder / path.name, path.read_bytes())
    return folder


class _Project(torch.autograd.Function):
    @staticmethod
    def forward(ctx, means: Tensor, quats: Tensor, log_scales: Tensor, viewmats: Tensor, Ks: Tensor, width: int,
                height: int, eps2d: float, near_plane: float) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        ctx.save_for_backward(means, quats, log_scales, viewmats, Ks)
        ctx.settings = (width, height, eps2d, near_plane)
        out = torch.ops.grasplat_splat.project_fwd(means, quats, log_scales, viewmats, Ks, width, height, eps2d,
                                                   near_plane)
        ctx.mark_non_differentiable(out[3])
        return out

    @staticmethod
    def backward(ctx, v_means2d: Tensor, v_conics: Tensor, v_depths: Tensor, _v_valid: Tensor):
        grads = torch.ops.grasplat_splat.project_bwd(*ctx.saved_tensors, *ctx.settings, v_means2d, v_conics, v_depths)
        return (*grads, None, None, None, None, None, None)


def project(means: Tensor, quats: Tensor, log_scales: Tensor, viewmats: Tensor, Ks: Tensor, width: int, height: int,
            eps2d: float = EPS2D, near_plane: float = NEAR_PLANE) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """brute.project's twin in the C++ kernel: screen means [C, N, 2], conics [C, N, 3], depths [C, N], valid [C, N].

    Differentiable w.r.t. means, quats and log_scales; cameras that need gradients take brute.project.
    """
    if viewmats.requires_grad or Ks.requires_grad:
        return brute.project(means, quats, log_scales, viewmats, Ks, width, height, eps2d, near_plane)
    load_kernel()
    dtype = means.dtype
    return _Project.apply(means.contiguous(), quats.contiguous(), log_scales.contiguous(),
                          viewmats.to(dtype).contiguous(), Ks.to(dtype).contiguous(), width, height, eps2d, near_plane)


class _SHColors(torch.autograd.Function):
    @staticmethod
    def forward(ctx, coeffs: Tensor, means: Tensor, centres: Tensor) -> Tensor:
        ctx.save_for_backward(coeffs, means, centres)
        return torch.ops.grasplat_splat.sh_fwd(coeffs, means, centres)

    @staticmethod
    def backward(ctx, v_colors: Tensor):
        return (*torch.ops.grasplat_splat.sh_bwd(*ctx.saved_tensors, v_colors), None)


def sh_colors(coeffs: Tensor, means: Tensor, viewmats: Tensor) -> Tensor:
    """sh.sh_colors's twin in the C++ kernel: per-camera colours [C, N, 3], same arguments.

    Differentiable w.r.t. the coefficients and the means; degree 0, and cameras that need gradients, take
    sh.sh_colors.
    """
    if sh.sh_degree(coeffs) == 0 or viewmats.requires_grad:
        return sh.sh_colors(coeffs, means, viewmats)
    load_kernel()
    dtype = coeffs.dtype
    return _SHColors.apply(coeffs.contiguous(), means.to(dtype).contiguous(),
                           sh.camera_centres(viewmats.to(dtype)).contiguous())


class _Composite(torch.autograd.Function):
    @staticmethod
    def forward(ctx, means2d: Tensor, conics: Tensor, colors: Tensor, opacities: Tensor, depths: Tensor,
                radii: Tensor, width: int, height: int) -> tuple[Tensor, Tensor]:
        record = any(ctx.needs_input_grad[:4])  # the composited pairs, kept for the backward
        out, alpha, offsets, ids, pair_offsets, keys, vis = torch.ops.grasplat_splat.rasterize_fwd(
            means2d, conics, colors, opacities, depths, radii, width, height, record)
        ctx.save_for_backward(means2d, conics, colors, opacities, offsets, ids, alpha, pair_offsets, keys, vis)
        return out, alpha

    @staticmethod
    def backward(ctx, v_out: Tensor, v_alpha: Tensor):
        grads = torch.ops.grasplat_splat.rasterize_bwd(*ctx.saved_tensors, v_out.contiguous(), v_alpha.contiguous())
        return (*grads, None, None, None, None)


def composite(means2d: Tensor, conics: Tensor, colors: Tensor, opacities: Tensor, depths: Tensor, radii: Tensor,
              width: int, height: int) -> tuple[Tensor, Tensor]:
    """Features [C, H, W, D] and alpha [C, H, W, 1] with the C++ kernel: reference.composite's twin, same
    arguments."""
    load_kernel()
    cams, dtype = means2d.shape[0], means2d.dtype
    out, alpha = _Composite.apply(means2d.contiguous(), conics.contiguous(), colors.contiguous(),
                                  opacities.expand(cams, -1).contiguous(), depths.detach().contiguous(),
                                  radii.to(dtype).contiguous(), width, height)
    return out, alpha[..., None]
