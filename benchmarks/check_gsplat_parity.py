"""GPU parity check: gsplat's CUDA rasteriser vs the C++ CPU kernel on the same random scenes.

Needs a CUDA machine with gsplat 1.5.3 (the set-up installs it; it compiles its CUDA code on first
use). Renders each scene with backend "gsplat" on CUDA and "cpu" on the CPU, prints the
largest image differences and the relative gradient differences per parameter, and exits 1 when
they exceed the tolerances (images 1e-4, gradients 1e-3 relative: float32 on both sides, and CUDA's
fast exp). Run: `python -m benchmarks.check_gsplat_parity`.
"""

from __future__ import annotations

import sys

import torch

from pipeline.splat.render import render
from tests.pipeline.splat.scenes import cameras, scene

IMAGE_TOL, GRAD_TOL = 1e-4, 1e-3


def _run(params, views, Ks, width, height, backend, device):
    leaves = [p.to(device).clone().requires_grad_() for p in params]
    out = render(*leaves, views.to(device), Ks.to(device), width, height, torch.ones(3, device=device),
                 backend=backend)
    (out.rgb.sum() + 0.5 * out.alpha.sum()).backward()
    return [t.detach().cpu() for t in (out.rgb, out.alpha, out.depth)], [p.grad.cpu() for p in leaves]


def main() -> int:
    if not torch.cuda.is_available():
        print("no CUDA device: nothing to compare")
        return 2
    worst_image = worst_grad = 0.0
    for n, (width, height), coeffs in ((500, (64, 48), 1), (5000, (128, 128), 16), (20000, (256, 192), 9)):
        params = scene(n, seed=n, sh_coeffs=coeffs, dtype=torch.float32)
        views, Ks = cameras(width, height, torch.float32)
        gpu_images, gpu_grads = _run(params, views, Ks, width, height, "gsplat", "cuda")
        cpu_images, cpu_grads = _run(params, views, Ks, width, height, "cpu", "cpu")
        image = max((a - b).abs().max().item() for a, b in zip(gpu_images[:2], cpu_images[:2], strict=True))
        grads = [((a - b).norm() / b.norm().clamp_min(1e-12)).item() for a, b in zip(gpu_grads, cpu_grads, strict=True)]
        worst_image, worst_grad = max(worst_image, image), max(worst_grad, *grads)
        names = ("means", "quats", "log_scales", "opacity_logits", "sh")
        print(f"{n:>6} Gaussians {width}x{height} SH {coeffs}: max |rgb/alpha diff| {image:.2e}; gradient rel diff "
              + ", ".join(f"{k} {g:.1e}" for k, g in zip(names, grads, strict=True)))
    ok = worst_image <= IMAGE_TOL and worst_grad <= GRAD_TOL
    print("PARITY OK" if ok else "PARITY FAILED", f"(image {worst_image:.2e}, gradient {worst_grad:.2e})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
