"""The photometric loss's render step with several views per scene: V views of one hand + object scene in one
render_scene call, forward and backward to the MANO parameters, per view.

Baseline (same run): the same V views rendered by V calls of one view each, in rounds alternating with it
(benchmarks.rounds). Scene: the open hand's face-bound Gaussians (2 on each of its 1,552 closed faces) at its rest
pose, beside bench_rasterizer's object-sized shell of 12,000 Gaussians, at the training render size, from views
on an orbit 35 cm away; one torch thread per process, as training's workers run.
Run: `python -m benchmarks.bench_photometric_views [--views 4] [--size 96] [--rounds 5]`.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from benchmarks.bench_rasterizer import shell_scene
from benchmarks.rounds import load_line, medians
from pipeline.hand import HandLayer, load_hand
from pipeline.handsplat.model import bind_to_faces
from pipeline.handsplat.scene import render_scene
from pipeline.render.cameras import intrinsics, orbit
from pipeline.splat.gaussians import Gaussians


def scene(size: int, views: int) -> tuple:
    """The hand layer, the hand and object models, and V cameras [1, V, 4, 4] with intrinsics [1, V, 3, 3]."""
    asset = load_hand(None)
    hand = bind_to_faces(asset, per_face=2, sh_degree=1).requires_grad_(False)
    (means, quats, log_scales, logits, sh), _, _ = shell_scene(12_000, size)
    obj = Gaussians(means=means.detach() + torch.tensor([0.0, 0.0, 0.05]), quats=quats.detach(),
                    log_scales=log_scales.detach(), opacity_logits=logits.detach(), sh0=sh.detach()[:, :1],
                    shN=sh.detach()[:, 1:]).requires_grad_(False)
    fx, fy, cx, cy = intrinsics(size, size, 40.0)
    K = torch.tensor([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], dtype=torch.float32)
    viewmats = torch.linalg.inv(torch.as_tensor(orbit(np.zeros(3), 0.35, views), dtype=torch.float32))
    return HandLayer(asset), hand, obj, viewmats[None], K.expand(1, views, 3, 3).contiguous()


def step(layer: HandLayer, hand: Gaussians, obj: Gaussians, viewmats: torch.Tensor, Ks: torch.Tensor, size: int,
         per_call: int) -> None:
    """The views of viewmats rendered per_call at a time, and the loss's gradient to the MANO parameters."""
    params = [torch.zeros(1, 3, requires_grad=True), torch.zeros(1, 45, requires_grad=True),
              torch.zeros(1, 3, requires_grad=True)]
    loss = torch.zeros(())
    for first in range(0, viewmats.shape[1], per_call):
        views = slice(first, first + per_call)
        out = render_scene(hand, layer, layer.sealed_faces, params[0], params[1], torch.zeros(1, 10), params[2],
                           [obj], None, viewmats[:, views], Ks[:, views], size, size, torch.ones(3), "cpu")
        loss = loss + out.rgb.mean()
    loss.backward()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--views", type=int, default=4)
    parser.add_argument("--size", type=int, default=96)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    layer, hand, obj, viewmats, Ks = scene(args.size, args.views)
    seconds = medians({"one call": lambda: step(layer, hand, obj, viewmats, Ks, args.size, args.views),
                       "one call per view": lambda: step(layer, hand, obj, viewmats, Ks, args.size, 1)}, args.rounds)
    together, apart = seconds["one call"] / args.views, seconds["one call per view"] / args.views
    print(load_line(args.rounds))
    print(f"{args.views} views at {args.size} px, {len(hand) + len(obj)} Gaussians, forward and backward: "
          f"{1e3 * together:.1f} ms per view in one call, {1e3 * apart:.1f} ms per view in one call each "
          f"(baseline): {apart / together:.2f}x")


if __name__ == "__main__":
    main()
