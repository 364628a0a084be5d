"""EWA projection of 3D Gaussians on the CPU: the fused C++ kernel vs the torch projection, forward and backward.

Baseline (same run): pipeline.splat.brute.project, the torch projection every backend used before the fused
kernel (and the reference and brute-force backends still use), on the same scene: bench_rasterizer's object-sized
shell seen by one camera at 128 px. Both run in this process with one torch thread, as a stage worker runs.
Run: `python -m benchmarks.bench_projection` (under a minute).
"""

from __future__ import annotations

import argparse
from functools import partial

import torch

from benchmarks.bench_rasterizer import shell_scene
from benchmarks.rounds import load_line, medians
from pipeline.splat import brute, cpu

COUNTS = (2_000, 10_000, 50_000)


def projection_step(project, params: list[torch.Tensor], view: torch.Tensor, K: torch.Tensor) -> None:
    """One projection and its backward pass (gradients of means, quats and log-scales)."""
    means2d, conics, depths, _ = project(*params[:3], view, K, 128, 128)
    (means2d.sum() + conics.sum() + depths.sum()).backward()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=list(COUNTS), help="Gaussians per scene")
    parser.add_argument("--repeats", type=int, default=20, help="alternating rounds")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cpu.load_kernel()
    print(load_line(args.repeats))
    print(f"{'gaussians':>9} {'fused f+b ms':>12} {'torch f+b ms':>12} {'speed-up':>8}")
    for count in args.counts:
        params, view, K = shell_scene(count, 128)
        seconds = medians({"fused": partial(projection_step, cpu.project, params, view, K),
                           "torch": partial(projection_step, brute.project, params, view, K)}, args.repeats)
        fused, torch_ = seconds["fused"], seconds["torch"]
        print(f"{count:>9} {fused * 1e3:>12.2f} {torch_ * 1e3:>12.2f} {torch_ / fused:>7.1f}x", flush=True)


if __name__ == "__main__":
    main()
