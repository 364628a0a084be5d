"""3DGS rasterisation on the CPU: the C++ kernel vs gsplat's own pure-torch rasteriser and the project's torch
reference, forward and backward.

Baselines (same run, same scene): the fixed peer, gsplat 1.5.3's autograd rasteriser as installed with CPU ports of
its CUDA-only index kernels and nerfacc's scan (benchmarks.gsplat_peer), whose images and gradients are compared
with the kernel's; and pipeline.splat.reference, the pure-torch tiled rasteriser (the tests' oracle).
Scene: an object-sized shell of Gaussians (radius 8 cm, SH degree 3) seen from 35 cm with a 40 degree
field of view, so the object fills the image as in the render stage's views; every backend composites colour and
depth. Times are medians of rounds that alternate the three backends' forwards and forward+backwards after a
warm-up (benchmarks.rounds), so the machine's drift falls on all of them alike. Peak memory (resident high-water
mark of one forward+backward above the process's state with every backend's code loaded) is measured in a process
of its own per backend and size. For the kernel it also counts the (pixel, Gaussian) pairs its compositing
evaluates and composites, and times its compositing op's backward against its forward. Run:
`python -m benchmarks.bench_rasterizer` (about 6 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from collections.abc import Callable

import numpy as np
import torch

from benchmarks import gsplat_peer
from benchmarks.rounds import load_line, medians
from pipeline.core.camera import look_at
from pipeline.render.cameras import intrinsics
from pipeline.splat import cpu, reference
from pipeline.splat.render import render
from pipeline.splat.sh import sh_colors

COUNTS = (2_000, 10_000, 50_000)
BACKENDS = ("cpu", "peer", "reference")
SIZES = (64, 128, 256)


def shell_scene(count: int, size: int) -> tuple[list[torch.Tensor], torch.Tensor, torch.Tensor]:
    """Gaussians [count] on an 8 cm shell (SH degree 3); the camera [1, 4, 4] 35 cm away, intrinsics [1, 3, 3]."""
    g = torch.Generator().manual_seed(count)
    radius = 0.08
    dirs = torch.nn.functional.normalize(torch.randn(count, 3, generator=g), dim=-1)
    spacing = math.sqrt(4 * math.pi * radius**2 / count)
    params = [radius * dirs, torch.randn(count, 4, generator=g),
              torch.full((count, 3), math.log(0.8 * spacing)) + 0.2 * torch.randn(count, 3, generator=g),
              torch.logit(0.3 + 0.6 * torch.rand(count, generator=g)), 0.3 * torch.randn(count, 16, 3, generator=g)]
    c2w = torch.as_tensor(look_at(np.array([0.0, -0.35, 0.1]), np.zeros(3)), dtype=torch.float32)
    fx, fy, cx, cy = intrinsics(size, size, 40.0)
    K = torch.tensor([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], dtype=torch.float32)
    return [p.requires_grad_() for p in params], torch.linalg.inv(c2w)[None], K[None]


def _status_mb(field: str) -> float:
    """A memory field of /proc/self/status (VmRSS, VmHWM) in MB."""
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith(field + ":")) / 1024


def _reset_peak() -> None:
    """Sets this process's resident high-water mark to its current size (it starts at the parent's when forked)."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


def _features(params: list[torch.Tensor], view: torch.Tensor, K: torch.Tensor, size: int,
              backend: str) -> torch.Tensor:  # -> [1, H, W, 5] RGB, depth, alpha
    """The scene's colour, expected depth and alpha by one backend."""
    if backend == "peer":
        return torch.cat(gsplat_peer.render(*params, view, K, size, size), -1)
    out = render(*params, view, K, size, size, backend=backend)
    return torch.cat([out.rgb, out.depth, out.alpha], -1)


def steps(params: list[torch.Tensor], view: torch.Tensor, K: torch.Tensor, size: int,
          backend: str) -> dict[str, Callable[[], object]]:
    """One backend's forward and forward+backward on the scene."""

    def forward():
        with torch.no_grad():
            return _features(params, view, K, size, backend)

    def both():
        _features(params, view, K, size, backend).sum().backward()

    return {"forward": forward, "forward_backward": both}


def timings(count: int, size: int) -> dict[str, dict[str, float]]:
    """Seconds per forward and per forward+backward of every backend, in rounds alternating all of them."""
    params, view, K = shell_scene(count, size)
    rounds = 3 if count * size > 10_000 * 128 else 5
    with gsplat_peer.cpu_ports():
        cases = {(b, name): fn for b in BACKENDS for name, fn in steps(params, view, K, size, b).items()}
        seconds = medians(cases, rounds)
    return {b: {name: seconds[(b, name)] for name in ("forward", "forward_backward")} for b in BACKENDS}


def measure(backend: str, count: int, size: int) -> dict:
    """Peak memory in MB of one forward+backward in this process, with the backend's extra figures."""
    params, view, K = shell_scene(count, size)
    with gsplat_peer.cpu_ports():  # imports gsplat and nerfacc
        if backend == "cpu":
            cpu.load_kernel()
        _reset_peak()
        base = _status_mb("VmRSS")
        steps(params, view, K, size, backend)["forward_backward"]()
        peak = _status_mb("VmHWM") - base
        extra = {"cpu": composite_ops, "peer": against_kernel}.get(backend, lambda *_: {})(params, view, K, size)
    return {"peak_mb": peak, **extra}


def against_kernel(params: list[torch.Tensor], view: torch.Tensor, K: torch.Tensor, size: int) -> dict:
    """How far the peer's images (largest absolute difference in colour, alpha and alpha-weighted depth) and gradients
    (largest relative L2 error over the parameters) are from the kernel's."""
    images, grads = [], []
    for backend in ("peer", "cpu"):
        for p in params:
            p.grad = None
        image = _features(params, view, K, size, backend)
        image.sum().backward()
        rgb, depth, alpha = image.detach().split([3, 1, 1], -1)
        images.append(torch.cat([rgb, depth * alpha, alpha], -1))
        grads.append([p.grad for p in params])
    error = max(float((a - b).norm() / b.norm()) for a, b in zip(*grads, strict=True))
    return {"image_diff": float((images[0] - images[1]).abs().max()), "grad_error": error}


def composite_ops(params: list[torch.Tensor], view: torch.Tensor, K: torch.Tensor, size: int) -> dict:
    """The kernel's compositing alone: its (pixel, Gaussian) pairs evaluated and composited, and the median seconds
    of its forward and backward ops."""
    means, quats, log_scales, logits, sh = (p.detach() for p in params)
    means2d, conics, depths, valid = cpu.project(means, quats, log_scales, view, K, size, size)
    opacity = torch.sigmoid(logits)
    radii = reference.screen_radii(means2d, conics, opacity, valid, size, size).to(means.dtype).contiguous()
    args = (means2d.contiguous(), conics.contiguous(),
            torch.cat([sh_colors(sh, means, view), depths[..., None]], -1).contiguous(), opacity[None].contiguous())
    ops = torch.ops.grasplat_splat
    _, evaluated, composited = ops.rasterize_pairs(*args, depths.contiguous(), radii, size, size).tolist()
    out, alpha, offsets, ids, *pairs = ops.rasterize_fwd(*args, depths.contiguous(), radii, size, size, True)
    grads = torch.ones_like(out), torch.ones_like(alpha)
    seconds = medians({"fwd": lambda: ops.rasterize_fwd(*args, depths.contiguous(), radii, size, size, True),
                       "bwd": lambda: ops.rasterize_bwd(*args, offsets, ids, alpha, *pairs, *grads)})
    return {"evaluated": evaluated, "composited": composited, "composite_fwd": seconds["fwd"],
            "composite_bwd": seconds["bwd"]}


def _in_subprocess(backend: str, count: int, size: int) -> dict:
    out = subprocess.run([sys.executable, "-m", "benchmarks.bench_rasterizer", "--one", backend, str(count), str(size)],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


COLUMNS = ("kernel fwd ms", "kernel f+b ms", "kernel bwd/fwd", "peer fwd ms", "peer f+b ms", "f+b vs peer",
           "fwd vs peer", "ref f+b ms", "f+b vs ref", "kernel MB", "peer MB", "ref MB", "MB/peer",
           "pairs evaluated/composited", "composite bwd/fwd", "peer image diff", "peer grad error")


def row(ours: dict, peer: dict, ref: dict) -> list[str]:
    """One case's cells, in the order of COLUMNS."""
    fb = "forward_backward"
    return [f"{ours['forward'] * 1e3:.1f}", f"{ours[fb] * 1e3:.1f}", f"{ours[fb] / ours['forward'] - 1:.2f}x",
            f"{peer['forward'] * 1e3:.1f}",
            f"{peer[fb] * 1e3:.1f}", f"{peer[fb] / ours[fb]:.1f}x", f"{peer['forward'] / ours['forward']:.1f}x",
            f"{ref[fb] * 1e3:.1f}", f"{ref[fb] / ours[fb]:.1f}x", f"{ours['peak_mb']:.1f}", f"{peer['peak_mb']:.1f}",
            f"{ref['peak_mb']:.1f}", f"{ours['peak_mb'] / max(peer['peak_mb'], 1e-9):.3f}",
            f"{ours['evaluated'] / 1e6:.2f}M/{ours['composited'] / 1e6:.2f}M "
            f"{ours['evaluated'] / max(ours['composited'], 1):.2f}x",
            f"{ours['composite_bwd'] / ours['composite_fwd']:.2f}x", f"{peer['image_diff']:.1e}",
            f"{peer['grad_error']:.1e}"]


def main(counts: list[int], sizes: list[int]) -> None:
    print(f"torch threads: {torch.get_num_threads()}; {load_line()}")
    print(f"{'gaussians':>9} {'px':>4} " + " ".join(COLUMNS))
    for count in counts:
        for size in sizes:
            seconds = timings(count, size)
            cells = row(*({**seconds[b], **_in_subprocess(b, count, size)} for b in BACKENDS))
            print(f"{count:>9} {size:>4} " + " ".join(f"{c:>{len(h)}}" for c, h in zip(cells, COLUMNS, strict=True)),
                  flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=list(COUNTS), help="Gaussians per scene")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES), help="image edges in pixels")
    parser.add_argument("--one", nargs=3, metavar=("BACKEND", "COUNT", "SIZE"),
                        help="one backend's memory and extra figures for one case, as JSON")
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(args.one[0], int(args.one[1]), int(args.one[2]))))
    else:
        main(args.counts, args.sizes)
