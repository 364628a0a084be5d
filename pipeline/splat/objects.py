"""One object's 3DGS fit from its rendered views: Gaussians on the mesh surface coloured by the views, fitted with
the paper's loss, retried once more calmly after a divergence, and scored on the held-out views."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.core import meshes
from pipeline.core.views import Views, load_views
from pipeline.splat.densify import DensifySettings
from pipeline.splat.fit import FitDiverged, FitSettings, calmer, evaluate, fit, scene_scale, with_iterations
from pipeline.splat.gaussians import Gaussians, observed_colors, surface_init
from pipeline.splat.render import resolve_backend

RUN_TIMES = ("seconds", "cpu_seconds")  # logged, not kept in the table: they vary between runs
# The object fit as tuned: 600 steps densifying from step 100 to 560 every 100 steps, the learning rates of scales and
# colours raised from gsplat's defaults (tuned for 30k steps) for the short CPU schedule, the others gsplat's.
OBJECT_FIT = FitSettings(iterations=600, lr_scales=1e-2, lr_sh0=1e-2, lr_shN=1e-3,
                         densify=DensifySettings(start=100, stop=560, every=100))


@dataclass(frozen=True)
class ObjectFitSettings:
    """Initial Gaussian count, colour degree, steps, backend and seed of every object fit (params: fit_objects)."""

    gaussians: int = 8000
    sh_degree: int = 2
    iterations: int = 400
    backend: str = "auto"
    seed: int = 0
    sheet_views: int = 4  # held-out views on the side-by-side sheet

    def fit(self) -> FitSettings:
        """OBJECT_FIT run for iterations steps (densifying over the same fractions of the run), on backend, from
        seed."""
        return dataclasses.replace(with_iterations(OBJECT_FIT, self.iterations), backend=self.backend, seed=self.seed)


def initial_model(mesh, train: Views, depths: np.ndarray, count: int, sh_degree: int, seed: int) -> Gaussians:
    """Gaussians on the mesh surface, coloured by the training images where views see them."""
    model = surface_init(mesh, count, sh_degree, seed=seed)
    colors, seen = observed_colors(model.means.detach().numpy(), train.images.numpy(), depths,
                                   train.viewmats.numpy(), train.Ks.numpy())
    model.set_colors(colors[seen > 0], seen > 0)
    return model


def fit_object(obj: dict, rows: list[dict], s: ObjectFitSettings, base: Path) -> tuple[Gaussians, dict, list]:
    """Fit one object; retries once with calmer settings after a divergence (FitDiverged if both fail).

    Returns the model, its splats-table fields with its RUN_TIMES, and (ground truth, render) pairs of held-out
    views.
    """
    train_rows = [r for r in rows if r["split"] == "train"]
    test_rows = [r for r in rows if r["split"] == "test"]
    if not train_rows:
        raise ValueError("no training views of this object in the views table")
    mesh = meshes.load_object_mesh(obj, base)
    train, depths = load_views(train_rows, base)
    test, _ = load_views(test_rows or train_rows[: s.sheet_views], base)  # the sheet still shows training views
    settings, failure = s.fit(), None
    for attempt in (1, 2):
        model = initial_model(mesh, train, depths, s.gaussians, s.sh_degree, settings.seed)
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        try:
            fit(model, train, settings, scene_scale(train.viewmats))
        except FitDiverged as exc:
            failure = exc
            settings = calmer(s.fit())
            continue
        renders, psnr, ssim = evaluate(model, test, settings)
        fields = {"gaussians": len(model), "sh_degree": s.sh_degree, "iterations": settings.iterations,
                  "attempts": attempt, "seconds": time.perf_counter() - start_wall,
                  "cpu_seconds": time.process_time() - start_cpu, "train_views": len(train_rows),
                  "heldout_views": len(test_rows), "psnr": float(psnr.mean()) if test_rows else float("nan"),
                  "ssim": float(ssim.mean()) if test_rows else float("nan"),
                  "backend": resolve_backend(settings.backend, model.means.device)}
        pairs = list(zip(test.images[: s.sheet_views].numpy(), renders[: s.sheet_views].numpy(), strict=True))
        return model, fields, pairs
    raise FitDiverged(f"diverged twice (last: {failure})")
