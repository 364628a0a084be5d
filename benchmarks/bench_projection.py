"""EWA projection of 3D Gaussians on the CPU: the fused C++ kernel vs the torch projection, forward and backward.

Baseline (same run): pipeline.splat.brute.project, the torch projection every backend used before the fused
kernel (and the reference and brute-force backends still use), on the same scene: bench_rasterizer's object-sized
shell seen by one camera at 128 px. Both run in this process with one torch thread, as a stage worker runs.
Run: `python -m benchmarks.bench_projection` (under a minute).
"""

from __future__ import annotations

import argparse
import time

import torch

from benchmarks.bench_rasterizer import shell_scene
from pipeline.splat import brute, cpu

COUNTS = (2_000, 10_000, 50_000)


def seconds_per_call(project, params: list[torch.Tensor], view: torch.Tensor, K: torch.Tensor, repeats: int) -> float:
    """Mean seconds of one projection and its backward pass (gradients of means, quats and log-scales)."""
    def once():
        means2d, conics, depths, _ = project(*params[:3], view, K, 128, 128)
        (means2d.sum() + conics.sum() + depths.sum()).backward()

    once()
    start = time.perf_counter()
    for _ in range(repeats):
        once()
    return (time.perf_counter() - start) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=list(COUNTS), help="Gaussians per scene")
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cpu.load_kernel()
    print(f"{'gaussians':>9} {'fused f+b ms':>12} {'torch f+b ms':>12} {'speed-up':>8}")
    for count in args.counts:
        params, view, K = shell_scene(count, 128)
        fused = seconds_per_call(cpu.project, params, view, K, args.repeats)
        torch_ = seconds_per_call(brute.project, params, view, K, args.repeats)
        print(f"{count:>9} {fused * 1e3:>12.2f} {torch_ * 1e3:>12.2f} {torch_ / fused:>7.1f}x", flush=True)


if __name__ == "__main__":
    main()
