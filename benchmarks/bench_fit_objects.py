"""Per-object 3DGS fits on embedded objects: CPU seconds and held-out PSNR against the 30 dB bar.

Baseline (same run): the same fit's first `--baseline-steps` steps (before densification adds Gaussians) with the
pure-torch reference rasteriser, timed against those steps with the C++ kernel in alternating rounds
(benchmarks.rounds); the ratio compares seconds per step. The PSNR and CPU seconds are the whole fit's. Objects
are generated, rendered at the render stage's defaults (128 px, 64 views, 2x2 samples) into a temporary folder, and
fitted with the fit_objects defaults, in this process with one torch thread, as a stage worker runs.
Run: `python -m benchmarks.bench_fit_objects [--objects 6] [--baseline-steps 30] [--rounds 3]` (about a minute per
object).
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from functools import partial
from pathlib import Path

import numpy as np
import torch

from benchmarks.rounds import load_line, medians
from pipeline.core.meshes import load_object_mesh
from pipeline.core.views import load_views
from pipeline.hand import load_hand
from pipeline.objects.catalog import write_catalog
from pipeline.render.records import pack_views
from pipeline.render.renderer import OBJECT, Renderer, object_mesh
from pipeline.render.views import RenderSettings, render_object_views
from pipeline.splat.fit import fit, scene_scale
from pipeline.splat.objects import ObjectFitSettings, fit_object, initial_model
from pipeline.steps.ingest import ingest


def _render_objects(root: Path, count: int) -> tuple[list[dict], dict[str, list[dict]]]:
    write_catalog(root, count, seed=0)
    objects = ingest(root, "original", None, "auto", load_hand(None), 0.005, 0.2, root).objects.to_pylist()
    s = RenderSettings()
    renderer = Renderer(s.size, s.size, s.fov_deg, s.supersample)
    rows = []
    try:
        for obj in objects:
            mesh = load_object_mesh(obj, root)
            renderer.set_mesh(OBJECT, object_mesh(mesh, np.asarray(obj["base_color"])))
            rows += render_object_views(renderer, obj["object_id"], np.asarray(mesh.vertices), s)
    finally:
        renderer.close()
    views: dict[str, list[dict]] = {}
    for r in pack_views(rows, root / "images.parquet", root).to_pylist():
        views.setdefault(r["object_id"], []).append(r)
    return objects, views


def _fit_steps(obj: dict, rows: list[dict], s: ObjectFitSettings, root: Path, steps: int) -> None:
    """steps fitting steps of the object from its initial model, without densifying."""
    train_rows = [r for r in rows if r["split"] == "train"]
    train, depths = load_views(train_rows, root)
    model = initial_model(load_object_mesh(obj, root), train, depths, s.gaussians, s.sh_degree, 0)
    fit(model, train, dataclasses.replace(s.fit(), iterations=steps), scene_scale(train.viewmats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=6)
    parser.add_argument("--baseline-steps", type=int, default=30)
    parser.add_argument("--iterations", type=int, default=ObjectFitSettings.iterations, help="fitting steps")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds of the per-step timing")
    args = parser.parse_args()
    torch.set_num_threads(1)
    s = ObjectFitSettings(iterations=args.iterations)
    reference = dataclasses.replace(s, backend="reference")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        objects, views = _render_objects(root, args.objects)
        print(load_line(args.rounds))
        print(f"{'object':>12} {'gaussians':>9} {'cpu s':>6} {'PSNR dB':>8} {'SSIM':>6} {'kernel s/step':>13} "
              f"{'reference s/step':>16} {'speed-up':>8}")
        for obj in objects:
            rows = views[obj["object_id"]]
            _, fields, _ = fit_object(obj, rows, s, root)
            seconds = medians({k: partial(_fit_steps, obj, rows, settings, root, args.baseline_steps)
                               for k, settings in (("ours", s), ("theirs", reference))}, args.rounds)
            ours, theirs = seconds["ours"] / args.baseline_steps, seconds["theirs"] / args.baseline_steps
            print(f"{obj['object_id']:>12} {fields['gaussians']:>9} {fields['cpu_seconds']:>6.1f} "
                  f"{fields['psnr']:>8.2f} {fields['ssim']:>6.3f} {ours:>13.3f} {theirs:>16.3f} "
                  f"{theirs / ours:>7.1f}x", flush=True)
    print("bar: held-out PSNR >= 30 dB within 60 s of CPU per object")


if __name__ == "__main__":
    main()
