"""Hand layer forward+backward on CPU: ms per sample at batch 1, 64 and 1024.

Baseline (same run): the same samples pushed through the layer one at a time, as a per-sample loop
would. Run: `python -m benchmarks.bench_hand_layer`.
"""

from __future__ import annotations

import argparse
import functools

import torch

from benchmarks.rounds import load_line, medians
from pipeline.hand import HandLayer, load_hand


def _step(layer: HandLayer, rot: torch.Tensor, pose: torch.Tensor, betas: torch.Tensor) -> None:
    rot, pose = rot.detach().requires_grad_(), pose.detach().requires_grad_()
    out = layer(rot, pose, betas)
    (out.vertices.square().sum() + out.joints21.square().sum()).backward()


def _loop(layer: HandLayer, rot: torch.Tensor, pose: torch.Tensor, betas: torch.Tensor, samples: range) -> None:
    """The same samples one at a time (the baseline)."""
    for i in samples:
        _step(layer, rot[i:i + 1], pose[i:i + 1], betas[i:i + 1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", default="", help="MANO_RIGHT.pkl; the open hand asset when empty")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    layer = HandLayer(load_hand(args.model or None))
    print(f"hand: {layer.asset_name}, torch {torch.__version__}, threads {torch.get_num_threads()}; "
          f"{load_line(args.repeats)}")
    print(f"{'batch':>6} {'batched ms/sample':>18} {'loop ms/sample':>15} {'speed-up':>9}")
    for batch in (1, 64, 1024):
        g = torch.Generator().manual_seed(batch)
        rot, pose, betas = (torch.randn(batch, n, generator=g) * s for n, s in ((3, 1.0), (45, 0.3), (10, 1.0)))
        samples = range(min(batch, 64))
        seconds = medians({"batched": functools.partial(_step, layer, rot, pose, betas),
                           "loop": functools.partial(_loop, layer, rot, pose, betas, samples)}, args.repeats)
        batched, loop = 1000 * seconds["batched"] / batch, 1000 * seconds["loop"] / len(samples)
        print(f"{batch:>6} {batched:>18.3f} {loop:>15.3f} {loop / batched:>8.1f}x")


if __name__ == "__main__":
    main()
