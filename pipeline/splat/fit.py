"""Fitting 3D Gaussians to posed images with the paper's loss, and evaluating them on held-out views."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import Tensor

from pipeline.core.progress import track
from pipeline.core.views import Views
from pipeline.splat.densify import Densifier, DensifySettings
from pipeline.splat.gaussians import Gaussians
from pipeline.splat.losses import photometric_loss, psnr, ssim
from pipeline.splat.render import render


class FitDiverged(RuntimeError):
    """The loss or the parameters stopped being finite."""


@dataclass(frozen=True)
class FitSettings:
    """Optimiser, schedule and densification; learning rates are gsplat's defaults unless noted."""

    iterations: int = 1000
    lr_means: float = 1.6e-4  # x scene_scale(cameras), decayed exponentially to lr_means_final x this
    lr_means_final: float = 0.01
    lr_scales: float = 5e-3
    lr_quats: float = 1e-3
    lr_opacities: float = 5e-2
    lr_sh0: float = 2.5e-3
    lr_shN: float = 2.5e-3 / 20
    lr_scale: float = 1.0  # multiplies every rate: a retry after divergence lowers it
    densify: DensifySettings = field(default_factory=DensifySettings)
    background: tuple[float, float, float] = (1.0, 1.0, 1.0)
    backend: str = "auto"
    seed: int = 0


def with_iterations(s: FitSettings, iterations: int) -> FitSettings:
    """s run for iterations steps: densification starts and stops at the same fractions of the run, every as many
    steps as before (gsplat's refine_every)."""
    ratio = iterations / s.iterations
    d = s.densify
    densify = dataclasses.replace(d, start=int(d.start * ratio), stop=int(d.stop * ratio))
    return dataclasses.replace(s, iterations=iterations, densify=densify)


def calmer(s: FitSettings) -> FitSettings:
    """s for the one retry after a divergence: a third of every learning rate, no densification."""
    calm = dataclasses.replace(s.densify, start=s.iterations + 1)
    return dataclasses.replace(s, lr_scale=s.lr_scale / 3, densify=calm)


def _optimizer(model: Gaussians, s: FitSettings, scene_scale: float) -> torch.optim.Adam:
    rates = {"means": s.lr_means * scene_scale, "quats": s.lr_quats, "log_scales": s.lr_scales,
             "opacity_logits": s.lr_opacities, "sh0": s.lr_sh0, "shN": s.lr_shN}
    groups = [{"params": [getattr(model, name)], "lr": rate * s.lr_scale, "name": name}
              for name, rate in rates.items()]
    return torch.optim.Adam(groups, eps=1e-15)


Placement = Callable[[Gaussians, int], tuple[Tensor, Tensor, Tensor]]


def world(model: Gaussians, view: int) -> tuple[Tensor, Tensor, Tensor]:
    """Means [N, 3], quats [N, 4] and log-scales [N, 3] of world-space Gaussians, the same for every view."""
    return model.means, model.quats, model.log_scales


def _render_view(model: Gaussians, views: Views, k: int, s: FitSettings, place: Placement):
    means, quats, log_scales = place(model, k)
    width, height = views.size
    return render(means, quats, log_scales, model.opacity_logits, model.sh, views.viewmats[k:k + 1],
                  views.Ks[k:k + 1], width, height, torch.tensor(s.background), s.backend)


def fit(model: Gaussians, views: Views, s: FitSettings, scene_scale: float, place: Placement = world,
        penalty: Callable[[Gaussians], Tensor] | None = None, progress: str | None = None) -> list[float]:
    """Optimise model in place on views, one random view per step; returns the loss of every step (with
    progress, its steps are counted under that name: pipeline.core.progress).

    Raises FitDiverged when the loss or the parameters stop being finite.

    place gives the Gaussians as seen in view k (world ones by default; posed face-bound ones for the
    hand); penalty, if given, is added to the photometric loss.
    """
    gen = torch.Generator().manual_seed(s.seed)
    torch.manual_seed(s.seed)
    optimizer = _optimizer(model, s, scene_scale)
    means_group = next(g for g in optimizer.param_groups if g["name"] == "means")
    decay = s.lr_means_final ** (1 / max(1, s.iterations))
    densifier = Densifier(s.densify, scene_scale)
    losses = []
    for step in track(range(s.iterations), progress, unit="step"):
        k = int(torch.randint(len(views), (1,), generator=gen))
        out = _render_view(model, views, k, s, place)
        out.means2d.retain_grad()
        loss = photometric_loss(out.rgb, views.images[k:k + 1])
        if penalty is not None:
            loss = loss + penalty(model)
        if not torch.isfinite(loss):
            raise FitDiverged(f"loss is {loss.item()} at step {step}")
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        means_group["lr"] *= decay
        densifier.observe(out, *views.size)
        densifier.step(step, model, optimizer)
        losses.append(loss.item())
    if not all(torch.isfinite(p).all() for p in model.parameters()):
        raise FitDiverged("parameters are not finite after the last step")
    return losses


@torch.no_grad()
def evaluate(model: Gaussians, views: Views, s: FitSettings,
             place: Placement = world) -> tuple[Tensor, np.ndarray, np.ndarray]:
    """Renders [V, H, W, 3], PSNR [V] in dB and SSIM [V] on views."""
    rgb = torch.cat([_render_view(model, views, k, s, place).rgb for k in range(len(views))]).clamp(0, 1)
    return rgb, psnr(rgb, views.images).numpy(), ssim(rgb, views.images).numpy()


def scene_scale(viewmats: Tensor) -> float:  # [V, 4, 4] world-to-camera
    """gsplat's scene scale: 1.1 x the largest distance of a camera centre from the centres' mean."""
    rot, trans = viewmats[:, :3, :3], viewmats[:, :3, 3]
    centres = -torch.einsum("vji,vj->vi", rot.double(), trans.double())
    return max(1.1 * float((centres - centres.mean(0)).norm(dim=1).max()), 1e-6)
