"""Adaptive density control for 3DGS fitting, after gsplat's DefaultStrategy (clone, split, prune).

Per step, the norm of each visible Gaussian's screen-space mean gradient (in gsplat's units: pixels
scaled by half the image size) is accumulated; every `every` steps between start and stop, Gaussians
whose mean gradient exceeds grad_threshold are cloned when small (largest scale at most small_scale
x the scene scale) or split in two samples, scaled by 1/1.6, when large; Gaussians under
prune_opacity or larger than large_scale x the scene scale are removed. New Gaussians start with zero
Adam moments, as in gsplat. The optional opacity reset (every reset_every steps, to twice
prune_opacity) is written as intended, without gsplat 1.5.3's precedence bug that never fires it.
Face-bound Gaussians keep their face index through clones and splits; their scales are then local.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from pipeline.core.rotations import quat_to_rotmat
from pipeline.splat.gaussians import NAMES, Gaussians
from pipeline.splat.render import Rendered


@dataclass(frozen=True)
class DensifySettings:
    """When and how Gaussians are added and removed."""

    start: int = 100
    stop: int = 800
    every: int = 100
    grad_threshold: float = 2e-4
    small_scale: float = 0.01
    large_scale: float = 0.1
    prune_opacity: float = 0.005
    max_count: int = 40_000
    reset_every: int = 0  # 0: never


class Densifier:
    """Gradient statistics and the refinement steps for one fit."""

    def __init__(self, settings: DensifySettings, scene_scale: float) -> None:
        self.s, self.scene_scale = settings, scene_scale
        self.grad2d: Tensor | None = None
        self.count: Tensor | None = None

    def observe(self, out: Rendered, width: int, height: int) -> None:
        """Accumulate screen-space gradient norms after backward (out.means2d must retain its gradient)."""
        grad = out.means2d.grad
        if grad is None:
            return
        cams = grad.shape[0]
        scaled = grad * torch.tensor([width / 2 * cams, height / 2 * cams], dtype=grad.dtype)
        visible = (out.radii > 0).all(-1)  # [C, N]
        norms = torch.where(visible, scaled.norm(dim=-1), torch.zeros_like(scaled[..., 0])).sum(0)
        if self.grad2d is None or len(self.grad2d) != len(norms):
            self.grad2d, self.count = torch.zeros_like(norms), torch.zeros_like(norms)
        self.grad2d += norms.detach()
        self.count += visible.sum(0).to(norms.dtype)

    def step(self, step: int, model: Gaussians, optimizer: torch.optim.Optimizer) -> None:
        """Refine and/or reset opacities when this step is due."""
        s = self.s
        if s.start <= step < s.stop and step > 0 and step % s.every == 0 and self.grad2d is not None:
            self._refine(model, optimizer)
            self.grad2d = self.count = None
        if s.reset_every > 0 and step > 0 and step % s.reset_every == 0:
            _reset_opacity(model, optimizer, 2 * s.prune_opacity)

    def _refine(self, model: Gaussians, optimizer: torch.optim.Optimizer) -> None:
        s = self.s
        high = self.grad2d / self.count.clamp_min(1) > s.grad_threshold
        if len(model) + int(high.sum()) > s.max_count:
            high = torch.zeros_like(high)
        largest = model.log_scales.data.exp().max(-1).values
        small = largest <= s.small_scale * self.scene_scale
        clone, split = high & small, high & ~small
        born = _children(model, clone, split)
        keep = ~split
        _edit(model, optimizer, keep, born)
        opacity = torch.sigmoid(model.opacity_logits.data)
        largest = model.log_scales.data.exp().max(-1).values
        prune = (opacity < s.prune_opacity) | (largest > s.large_scale * self.scene_scale)
        _edit(model, optimizer, ~prune, {})


def _children(model: Gaussians, clone: Tensor, split: Tensor) -> dict[str, Tensor]:
    """Parameters of the Gaussians to add: exact copies of clone, two samples of each split one."""
    data = {name: getattr(model, name).data for name in NAMES}
    if model.face_index is not None:
        data["face_index"] = model.face_index
    copies = {name: value[clone] for name, value in data.items()}
    parent = {name: value[split].repeat(2, *[1] * (value.dim() - 1)) for name, value in data.items()}
    rot = quat_to_rotmat(parent["quats"])
    offsets = torch.einsum("nij,nj->ni", rot, parent["log_scales"].exp() * torch.randn_like(parent["means"]))
    parent["means"] = parent["means"] + offsets
    parent["log_scales"] = parent["log_scales"] - math.log(1.6)
    return {name: torch.cat([copies[name], parent[name]]) for name in data}


def _edit(model: Gaussians, optimizer: torch.optim.Optimizer, keep: Tensor, born: dict[str, Tensor]) -> None:
    """Keep the Gaussians in keep and append born ones; Adam moments follow (zero for the new ones).

    Each parameter is replaced by a new Parameter (autograd caches a leaf's shape), in the model and
    in the optimizer alike.
    """
    for group in optimizer.param_groups:
        old = group["params"][0]
        name = next(n for n in NAMES if getattr(model, n) is old)
        value = old.data[keep]
        state = optimizer.state.pop(old, {})
        for key in ("exp_avg", "exp_avg_sq"):
            if key in state:
                moment = state[key][keep]
                state[key] = torch.cat([moment, torch.zeros_like(born[name])]) if born else moment
        new = torch.nn.Parameter((torch.cat([value, born[name]]) if born else value).contiguous())
        setattr(model, name, new)
        group["params"][0] = new
        if state:
            optimizer.state[new] = state
    if model.face_index is not None:
        kept = model.face_index[keep]
        model.face_index = torch.cat([kept, born["face_index"]]) if born else kept


def _reset_opacity(model: Gaussians, optimizer: torch.optim.Optimizer, ceiling: float) -> None:
    """Clamp opacities to at most ceiling and clear their Adam moments, as gsplat's reset does."""
    p = model.opacity_logits
    p.data = p.data.clamp(max=math.log(ceiling / (1 - ceiling)))
    for moment in optimizer.state.get(p, {}).values():
        if moment.dim() > 0:
            moment.zero_()
