"""3DGS rasterisation on the CPU: the C++ kernel vs the pure-torch tiled reference, forward and backward.

Baseline (same run): pipeline.splat.reference, the pure-torch tiled rasteriser, on the same scene.
Scene: an object-sized shell of Gaussians (radius 8 cm, SH degree 3) seen from 35 cm with a 40 degree
field of view, so the object fills the image as in the render stage's views. Each measurement runs
in its own process, so peak memory (resident high-water mark above the process's state before the
first render) belongs to one backend and one size alone.
Run: `python -m benchmarks.bench_rasterizer` (about 3 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time

import numpy as np
import torch

from pipeline.core.camera import look_at
from pipeline.render.cameras import intrinsics
from pipeline.splat.render import render

COUNTS = (2_000, 10_000, 50_000)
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


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def measure(backend: str, count: int, size: int) -> dict:
    """Seconds per forward and per forward+backward, and peak memory in MB, in this process."""
    params, view, K = shell_scene(count, size)
    base = _rss_mb()
    repeats = 2 if backend == "reference" and count * size > 10_000 * 128 else 5

    def forward():
        return render(*params, view, K, size, size, backend=backend)

    def both():
        out = forward()
        (out.rgb.sum() + out.alpha.sum()).backward()

    both()  # warm-up (and, for the kernel, loading the cached build)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - base
    timings = {}
    for name, fn in (("forward", forward), ("forward_backward", both)):
        start = time.perf_counter()
        for _ in range(repeats):
            with torch.set_grad_enabled(name != "forward"):
                fn()
        timings[name] = (time.perf_counter() - start) / repeats
    return {**timings, "peak_mb": peak}


def _in_subprocess(backend: str, count: int, size: int) -> dict:
    out = subprocess.run([sys.executable, "-m", "benchmarks.bench_rasterizer", "--one", backend, str(count), str(size)],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(counts: list[int], sizes: list[int]) -> None:
    print(f"torch threads: {torch.get_num_threads()}")
    print(f"{'gaussians':>9} {'px':>4} {'kernel fwd ms':>13} {'ref fwd ms':>10} {'kernel f+b ms':>13} "
          f"{'ref f+b ms':>10} {'f+b speed-up':>12} {'kernel MB':>9} {'ref MB':>7} {'memory ratio':>12}")
    for count in counts:
        for size in sizes:
            ours, ref = _in_subprocess("cpu", count, size), _in_subprocess("reference", count, size)
            print(f"{count:>9} {size:>4} {ours['forward'] * 1e3:>13.1f} {ref['forward'] * 1e3:>10.1f} "
                  f"{ours['forward_backward'] * 1e3:>13.1f} {ref['forward_backward'] * 1e3:>10.1f} "
                  f"{ref['forward_backward'] / ours['forward_backward']:>11.1f}x {ours['peak_mb']:>9.1f} "
                  f"{ref['peak_mb']:>7.1f} {ours['peak_mb'] / max(ref['peak_mb'], 1e-9):>12.3f}", flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=list(COUNTS), help="Gaussians per scene")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES), help="image edges in pixels")
    parser.add_argument("--one", nargs=3, metavar=("BACKEND", "COUNT", "SIZE"), help="measure one case, as JSON")
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(args.one[0], int(args.one[1]), int(args.one[2]))))
    else:
        main(args.counts, args.sizes)
