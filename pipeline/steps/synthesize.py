"""The synthesize stage's work: grasps for every object of a GraspXL-layout folder, fanned out over the executor,
written as mano_<k>.npy sequences with a contact sheet per object, and the grasp_tries table."""

from __future__ import annotations

import dataclasses
import io
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import torch

from pipeline.core import atomic, camera, meshes, tables
from pipeline.core.executor import map_ordered
from pipeline.core.rejects import Rejects, display_path
from pipeline.grasp.optimize import GraspModel
from pipeline.grasp.sequence import OBJECT_XY, TABLE_TOP, grasp_sequence, input_camera
from pipeline.grasp.sheet import write_contact_sheet
from pipeline.grasp.synthesize import SynthSettings, Try, final_tries, synthesize_grasps
from pipeline.grasp.target import GraspObject, load_grasp_object
from pipeline.ingest import graspxl


def _try_row(obj_id: str, t: Try, sequence_file: str, c2w: np.ndarray) -> dict:
    q = t.quality
    return {"object_id": obj_id, "attempt": t.attempt, "try_index": t.try_index, "candidate": t.candidate,
            "approach": t.approach, "passed": q.passed, "reason": q.reason,
            "contacts": q.contacts,
            "num_contacts": q.contact_count, "max_penetration": q.max_penetration, "pad_distance": q.pad_distance,
            "opposition": q.opposition, "hand_rot": t.grasp.rot, "hand_pose": t.grasp.pose,
            "hand_trans": t.grasp.trans, "sequence_file": sequence_file, "input_camera": c2w.reshape(16)}


def _save_npy(path: Path, data: dict) -> None:
    buf = io.BytesIO()
    np.save(buf, np.array(data, dtype=object), allow_pickle=True)
    atomic.write_bytes(path, buf.getvalue())


def _grasp_one(model: GraspModel, obj: GraspObject, folder: Path, settings: SynthSettings, base: Path,
               sheet_dir: Path | None) -> tuple[list[dict], str | None]:
    """Synthesise, write the passing sequences and the sheet; returns try rows and a reject reason."""
    table_z = float(obj.surface.vertices[:, 2].min())
    object_trans = np.array([*OBJECT_XY, TABLE_TOP - table_z])
    tries = synthesize_grasps(model, obj.surface, table_z, settings)
    if not tries:
        return [], f"no pinch across the object fits the hand from any of {settings.candidates} approach directions"
    finals = final_tries(tries)
    passing = [t for t in finals if t.quality.passed]
    kept = passing if len(passing) >= settings.min_grasps else []
    radius = camera.bounding_radius(obj.surface.vertices)
    rows, written = [], {}
    for k, t in enumerate(kept, start=1):
        seq = grasp_sequence(obj.object_id, t.grasp, model.open_pose(), model.asset.hands_mean, model.rest_wrist,
                             t.approach, object_trans)
        path = folder / f"mano_{k}.npy"
        _save_npy(path, seq)
        written[t.attempt] = (display_path(path, base), input_camera(seq, obj.object_id, model.rest_wrist, radius))
    for t in tries:  # a passing try is always the last of its slot
        kept_try = t.quality.passed and t.attempt in written
        seq_file, c2w = written[t.attempt] if kept_try else ("", np.full((4, 4), np.nan))
        rows.append(_try_row(obj.object_id, t, seq_file, c2w))
    if sheet_dir is not None:
        write_contact_sheet(sheet_dir / f"{obj.object_id}.png", model, obj, finals)
    if not passing:
        common = Counter(t.quality.reason for t in finals).most_common(1)[0][0]
        return rows, f"no grasp passed after {len(tries)} tries (most often: {common})"
    if not kept:
        return rows, (f"only {len(passing)} grasps passed after {len(tries)} tries, fewer than "
                      f"synthesize.min_grasps={settings.min_grasps}: no sequence written")
    return rows, None


def synthesize_dataset(root: Path, model: GraspModel, settings: SynthSettings, base: Path, rejects: Rejects,
                       sheet_dir: Path | None = None, dataset: str = "mano_dataset_1",
                       validator: Callable[[GraspObject], Callable[[Try], str | None]] | None = None,
                       workers: int = 1):
    """Grasp every object under root/object_dataset, writing its sequences; returns the grasp_tries table.

    validator(object), when given (picklable when workers > 1), checks each geometrically passing try of that
    object (e.g. a simulated trial); a try it refuses counts as failed and is retried. Objects fan out through
    the executor seam (workers local processes, or Ray)."""
    entries, problems = graspxl.find_objects(root)
    for item, path, reason in problems:
        rejects.add("object", item, display_path(path, base), reason)
    job = partial(GraspJob, model, settings, Path(root), dataset, base, sheet_dir, validator)
    rows = []
    for obj_rows, problem in map_ordered(_object_task, entries, workers, job, desc="grasps", cost=_mesh_bytes):
        rows += obj_rows
        if problem:
            rejects.add(*problem)
    return tables.build_table(tables.GRASP_TRIES, tables.rows_to_columns(tables.GRASP_TRIES, rows))


def _mesh_bytes(e) -> float:
    """A graspxl entry's mesh file size: larger meshes (handles, holes) take longest, with their convex
    decomposition and more tries."""
    try:
        return float(e.mesh_path.stat().st_size)
    except OSError:
        return 0.0


@dataclass(frozen=True)
class GraspJob:
    """What every object's grasping shares in one process: the hand model, the settings and where files go."""

    model: GraspModel
    settings: SynthSettings
    root: Path
    dataset: str
    base: Path
    sheet_dir: Path | None
    validator: Callable | None


def _object_task(job: GraspJob, e) -> tuple[list[dict], tuple | None]:
    """The try rows of one object (a graspxl entry) and its reject (kind, item, file, reason), if any; on one
    torch thread wherever it runs, so the bytes do not depend on the backend or the number of workers."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _grasp_entry(job, e)
    finally:
        torch.set_num_threads(threads)


def _grasp_entry(job: GraspJob, e) -> tuple[list[dict], tuple | None]:
    try:
        obj = load_grasp_object(e.object_id, e.mesh_path)
    except meshes.MeshError as exc:
        return [], ("object", e.object_id, display_path(e.mesh_path, job.base), str(exc))
    folder = job.root / job.dataset / e.size_class / e.object_id
    checked = dataclasses.replace(job.settings, validate=job.validator(obj)) if job.validator else job.settings
    obj_rows, problem = _grasp_one(job.model, obj, folder, checked, job.base, job.sheet_dir)
    return obj_rows, ("object", e.object_id, display_path(e.mesh_path, job.base), problem) if problem else None
