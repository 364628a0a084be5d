"""The fit_objects stage's work: every object's 3DGS fit from its object views, fanned out over the executor, with
its PLY and side-by-side sheet written as it finishes, and the splats and rejects tables."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import pyarrow as pa
import torch

from pipeline.core import tables
from pipeline.core.executor import map_ordered
from pipeline.core.preview import write_side_by_side
from pipeline.core.rejects import Rejects, display_path
from pipeline.core.sets import sets_of
from pipeline.splat.objects import RUN_TIMES, ObjectFitSettings, fit_object
from pipeline.splat.ply import write_ply

log = logging.getLogger("grasplat.fit_objects")


@dataclass(frozen=True)
class FitJob:
    """What a process's fits share: the settings, the folder written into and the one it becomes."""

    settings: ObjectFitSettings
    out: Path
    base: Path
    final: Path


def fit_job(s: ObjectFitSettings, out: Path, base: Path, threads: int, final: Path) -> FitJob:
    """A process's fit settings, on threads torch threads (0: as many as torch takes)."""
    if threads:
        torch.set_num_threads(threads)
    return FitJob(s, out, base, final)


def _fit_task(job: FitJob, item: tuple[dict, list[dict]]) -> tuple[dict | None, list[tuple]]:
    obj, rows = item
    s, out, base, final = job.settings, job.out, job.base, job.final
    problems = Rejects("fit_objects")
    object_id = obj["object_id"]
    try:
        model, fields, pairs = fit_object(obj, rows, s, base)
    except Exception as exc:  # the per-object boundary: divergence, a bad mesh, anything else
        problems.add("object", object_id, obj["mesh_path"], f"cannot fit 3DGS: {exc}".splitlines()[0])
        return None, problems.rows
    ply = out / "objects" / f"{object_id}.ply"
    write_ply(model.to_splats(), ply)
    write_side_by_side(out / "side_by_side" / f"{object_id}.png", pairs, fields["psnr"])
    log.info("fit %s: %d Gaussians, held-out PSNR %.2f dB, %.0f s CPU (%.0f s wall)", object_id, fields["gaussians"],
             fields["psnr"], fields["cpu_seconds"], fields["seconds"])
    kept = {k: v for k, v in fields.items() if k not in RUN_TIMES}
    named = display_path(final / "objects" / ply.name, base)
    return {"object_id": object_id, "ply_path": named, **kept}, problems.rows


def in_sets(objects: list[dict], splits: tuple[str, ...] | None, zeroshot_family: str = "") -> list[str]:
    """The ids of objects (rows of the objects table) in the given sets as training sees them (every one when
    splits is None)."""
    ids = [o["object_id"] for o in objects]
    sets = sets_of([o["split"] for o in objects], ids, zeroshot_family)
    return [o for o, s in zip(ids, sets, strict=True) if splits is None or s in splits]


def fit_objects(objects: pa.Table, views: pa.Table, s: ObjectFitSettings, out: Path, base: Path,
                only: list[str] | None = None, workers: int = 1, splits: tuple[str, ...] | None = None,
                final_dir: Path | None = None, zeroshot_family: str = "",
                grasped: set[str] | None = None) -> tuple[pa.Table, pa.Table]:
    """Fit every object (or those in only, of the given sets as training sees them: train, val, test, zeroshot,
    the generated zeroshot_family counted as zeroshot; of grasped, when given: the objects with a grasp, the only
    ones anything renders) that has object views, writing under out; returns the splats table (naming the PLYs
    under final_dir, out when None: what out becomes once the stage's set is complete) and the rejects table."""
    by_object: dict[str, list[dict]] = {}
    for r in views.to_pylist():
        if r["kind"] == "object":
            by_object.setdefault(r["object_id"], []).append(r)
    rejects = Rejects("fit_objects")
    todo, rows_in = [], objects.to_pylist()
    chosen = set(in_sets(rows_in, splits, zeroshot_family))
    if grasped is not None:
        chosen &= grasped
    for obj in rows_in:
        if (only is not None and obj["object_id"] not in only) or obj["object_id"] not in chosen:
            continue
        if obj["object_id"] in by_object:
            todo.append((obj, sorted(by_object[obj["object_id"]], key=lambda r: r["view_id"])))
        else:
            rejects.add("object", obj["object_id"], obj["mesh_path"], "no object views (rejected or not rendered)")
    threads = 1 if workers > 1 else 0
    results = map_ordered(_fit_task, todo, workers, partial(fit_job, s, out, base, threads, final_dir or out),
                          desc="fit_objects", gpu=True)
    rows = []
    for row, problems in results:
        rows += [row] if row is not None else []
        for problem in problems:
            rejects.add(*problem)
    return tables.build_table(tables.SPLATS, tables.rows_to_columns(tables.SPLATS, rows)), rejects.table()
