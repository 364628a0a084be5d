"""Per-object 3DGS fits from the render stage's object views: PLY, quality table, side-by-side sheets."""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch
from PIL import Image

from pipeline import preview, tables
from pipeline.camera import row_cameras
from pipeline.executor import map_ordered
from pipeline.ingest import meshes
from pipeline.ingest.dataset import Rejects, display_path
from pipeline.render.images import read_depth
from pipeline.splat.densify import DensifySettings
from pipeline.splat.fit import FitDiverged, FitSettings, Views, evaluate, fit, scene_scale
from pipeline.splat.gaussians import Gaussians, observed_colors, surface_init
from pipeline.splat.ply import write_ply
from pipeline.splat.render import resolve_backend

log = logging.getLogger("grasplat.fit_objects")
RUN_TIMES = ("seconds", "cpu_seconds")  # logged, not kept in the table: they vary between runs


def _default_fit() -> FitSettings:
    return FitSettings(iterations=700, lr_scales=1e-2, lr_sh0=1e-2, lr_shN=1e-3,
                       densify=DensifySettings(start=100, stop=560, every=100))


@dataclass(frozen=True)
class ObjectFitSettings:
    """Initial Gaussian count, colour degree and the optimiser settings of every object fit.

    The learning rates of scales and colours are raised from gsplat's defaults (tuned for 30k steps)
    for the short CPU schedule; the others are gsplat's.
    """

    count: int = 8000
    sh_degree: int = 2
    fit: FitSettings = field(default_factory=_default_fit)
    sheet_views: int = 4

    def safer(self) -> "ObjectFitSettings":
        """Settings for the one retry after a divergence: a third of the rates, no densification."""
        calm = dataclasses.replace(self.fit.densify, start=self.fit.iterations + 1)
        return dataclasses.replace(self, fit=dataclasses.replace(self.fit, lr_scale=self.fit.lr_scale / 3,
                                                                 densify=calm))


def load_views(rows: list[dict], base: Path) -> tuple[Views, np.ndarray]:
    """Images, cameras and depth maps [V, H, W] (metres) of views-table rows."""
    images = np.stack([np.asarray(Image.open(base / r["image_path"]).convert("RGB")) for r in rows])
    depths = np.stack([read_depth(base / r["depth_path"]) for r in rows])
    c2w, Ks = row_cameras(rows)
    views = Views(images=torch.as_tensor(images, dtype=torch.float32) / 255,
                  viewmats=torch.as_tensor(np.linalg.inv(c2w), dtype=torch.float32),
                  Ks=torch.as_tensor(Ks, dtype=torch.float32))
    return views, depths


def initial_model(mesh, train: Views, depths: np.ndarray, count: int, sh_degree: int, seed: int) -> Gaussians:
    """Gaussians on the mesh surface, coloured by the training images where views see them."""
    model = surface_init(mesh, count, sh_degree, seed=seed)
    colors, seen = observed_colors(model.means.detach().numpy(), train.images.numpy(), depths,
                                   train.viewmats.numpy(), train.Ks.numpy())
    model.set_colors(colors[seen > 0], seen > 0)
    return model


def fit_object(obj: dict, rows: list[dict], s: ObjectFitSettings, base: Path) -> tuple[Gaussians, dict, list]:
    """Fit one object; retries once with safer settings after a divergence (FitDiverged if both fail).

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
    settings, failure = s, None
    for attempt in (1, 2):
        model = initial_model(mesh, train, depths, settings.count, settings.sh_degree, settings.fit.seed)
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        try:
            fit(model, train, settings.fit, scene_scale(train.viewmats))
        except FitDiverged as exc:
            failure = exc
            settings = s.safer()
            continue
        renders, psnr, ssim = evaluate(model, test, settings.fit)
        fields = {"gaussians": len(model), "sh_degree": settings.sh_degree, "iterations": settings.fit.iterations,
                  "attempts": attempt, "seconds": time.perf_counter() - start_wall,
                  "cpu_seconds": time.process_time() - start_cpu, "train_views": len(train_rows),
                  "heldout_views": len(test_rows), "psnr": float(psnr.mean()) if test_rows else float("nan"),
                  "ssim": float(ssim.mean()) if test_rows else float("nan"),
                  "backend": resolve_backend(settings.fit.backend, model.means.device)}
        pairs = list(zip(test.images[: s.sheet_views].numpy(), renders[: s.sheet_views].numpy()))
        return model, fields, pairs
    raise FitDiverged(f"diverged twice (last: {failure})")


def write_side_by_side(path: Path, pairs: list, psnr: float) -> None:
    """Ground truth (top) over 3DGS render (bottom) for a few held-out views."""
    tiles = [[(gt * 255).round().astype(np.uint8), (fit_ * 255).round().astype(np.uint8)] for gt, fit_ in pairs]
    captions = [f"{psnr:.1f} dB" if i == 0 else "" for i in range(len(tiles))]
    preview.write_contact_sheet(path, tiles, captions)


_WORKER: dict = {}


def _init_worker(s: ObjectFitSettings, out: Path, base: Path, threads: int) -> None:
    if threads:
        torch.set_num_threads(threads)
    _WORKER.update(settings=s, out=out, base=base)


def _fit_task(item: tuple[dict, list[dict]]) -> tuple[dict | None, list[tuple]]:
    obj, rows = item
    s, out, base = _WORKER["settings"], _WORKER["out"], _WORKER["base"]
    problems = Rejects("fit_objects")
    object_id = obj["object_id"]
    try:
        model, fields, pairs = fit_object(obj, rows, s, base)
    except (FitDiverged, ValueError, OSError, meshes.MeshError) as exc:
        problems.add("object", object_id, obj["mesh_path"], f"cannot fit 3DGS: {exc}")
        return None, problems.rows
    ply = out / "objects" / f"{object_id}.ply"
    write_ply(model.to_splats(), ply)
    write_side_by_side(out / "side_by_side" / f"{object_id}.png", pairs, fields["psnr"])
    log.info("fit %s: %d Gaussians, held-out PSNR %.2f dB, %.0f s CPU (%.0f s wall)", object_id, fields["gaussians"],
             fields["psnr"], fields["cpu_seconds"], fields["seconds"])
    kept = {k: v for k, v in fields.items() if k not in RUN_TIMES}
    return {"object_id": object_id, "ply_path": display_path(ply, base), **kept}, problems.rows


def fit_objects(objects: pa.Table, views: pa.Table, s: ObjectFitSettings, out: Path, base: Path,
                only: list[str] | None = None, workers: int = 1) -> tuple[pa.Table, pa.Table]:
    """Fit every object (or those in only) that has object views; returns the splats and rejects tables."""
    by_object: dict[str, list[dict]] = {}
    for r in views.to_pylist():
        if r["kind"] == "object":
            by_object.setdefault(r["object_id"], []).append(r)
    rejects = Rejects("fit_objects")
    todo = []
    for obj in objects.to_pylist():
        if only is not None and obj["object_id"] not in only:
            continue
        if obj["object_id"] in by_object:
            todo.append((obj, sorted(by_object[obj["object_id"]], key=lambda r: r["view_id"])))
        else:
            rejects.add("object", obj["object_id"], obj["mesh_path"], "no object views (rejected or not rendered)")
    threads = 1 if workers > 1 else 0
    results = map_ordered(_fit_task, todo, workers, _init_worker, (s, out, base, threads), desc="fit_objects",
                          gpu=True)
    rows = []
    for row, problems in results:
        rows += [row] if row is not None else []
        for problem in problems:
            rejects.add(*problem)
    return tables.build_table(tables.SPLATS, tables.rows_to_columns(tables.SPLATS, rows)), rejects.table()
