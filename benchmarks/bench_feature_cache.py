"""One training epoch of the head on a frozen DINOv2 backbone, with and without the feature cache.

Baseline (same run): the backbone recomputed for every batch. With the cache the frozen ViT runs once
per image; the ratios compare per-epoch time (medians of `--epochs` alternating rounds, benchmarks.rounds),
without and with that one pass spread over `--epochs`.
The ViT-S/14 here has random weights (no checkpoint is downloaded); its cost is that of the real one.
Run: `python -m benchmarks.bench_feature_cache [--images 32 --size 224 --epochs 10]`.
"""

from __future__ import annotations

import argparse

import torch

from benchmarks.rounds import load_line, medians
from pipeline.model.backbone import FrozenViT
from pipeline.model.head import HeadConfig
from pipeline.model.regressor import GraspRegressor
from pipeline.model.vit import DinoV2, ViTConfig


def _epoch(model: GraspRegressor, inputs: torch.Tensor, cached: bool, optimizer, batch: int) -> None:
    for i in range(0, len(inputs), batch):
        x = inputs[i:i + batch]
        p = model.from_features(x) if cached else model(x)
        loss = (p.transl_norm ** 2).mean() + (p.wrist_rot ** 2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=32)
    parser.add_argument("--size", type=int, default=224)
    parser.add_argument("--epochs", type=int, default=10)
    parser.add_argument("--batch", type=int, default=8)
    args = parser.parse_args()
    torch.manual_seed(0)
    vit = DinoV2(ViTConfig(pos_grid=args.size // 14))
    model = GraspRegressor(FrozenViT(vit), HeadConfig(), torch.zeros(3), torch.ones(3))
    optimizer = torch.optim.AdamW(model.head.parameters(), lr=1e-4)
    images = torch.rand(args.images, 3, args.size, args.size)

    def features() -> torch.Tensor:
        with torch.no_grad():
            return torch.cat([model.backbone(images[i:i + args.batch]) for i in range(0, len(images), args.batch)])

    feats = features()
    seconds = medians({"uncached": lambda: _epoch(model, images, False, optimizer, args.batch),
                       "cached": lambda: _epoch(model, feats, True, optimizer, args.batch),
                       "feature_pass": features}, args.epochs)
    uncached, cached, feature_pass = seconds["uncached"], seconds["cached"], seconds["feature_pass"]
    amortised = cached + feature_pass / args.epochs
    print(load_line(args.epochs))
    print(f"{args.images} images at {args.size} px, ViT-S/14 frozen, epochs in rounds of {args.epochs}; one feature "
          f"pass {feature_pass:.2f} s")
    print(f"per epoch: without cache {uncached:.2f} s; with cache {cached:.2f} s ({uncached / cached:.1f}x), "
          f"{amortised:.2f} s counting the feature pass over {args.epochs} epochs ({uncached / amortised:.1f}x)")


if __name__ == "__main__":
    main()
