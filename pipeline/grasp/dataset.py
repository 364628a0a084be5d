"""Grasps for every object of a GraspXL-layout folder, written as mano_<k>.npy sequences."""

from __future__ import annotations

import dataclasses
import io
import logging
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import trimesh

from pipeline import atomic, camera, preview, tables
from pipeline.executor import map_ordered
from pipeline.grasp.optimize import GraspModel
from pipeline.grasp.sequence import grasp_sequence
from pipeline.grasp.surface import ObjectSurface
from pipeline.grasp.synthesize import SynthSettings, Try, final_tries, synthesize_grasps
from pipeline.ingest import graspxl, meshes
from pipeline.ingest.dataset import Rejects, display_path
from pipeline.render.skin import SKIN

log = logging.getLogger("grasplat.synthesize")
TABLE_TOP = 0.5  # GraspXL's world: the table top is at z = 0.5 m
OBJECT_XY = (1.0, 0.0)
FOV_DEG = camera.INPUT_FOV_DEG
SHEET_TILE = 160


@dataclass(frozen=True)
class GraspObject:
    """An object to grasp: its closed surface and what its contact sheet needs."""

    object_id: str
    surface: ObjectSurface
    mesh: trimesh.Trimesh  # as loaded, with texture visuals when present
    color: np.ndarray  # [3]


def load_grasp_object(object_id: str, path: Path) -> GraspObject:
    """Load and check a mesh (metres, centred); raises MeshError with the reason."""
    info = meshes.load_mesh(path, object_id)
    return GraspObject(object_id, ObjectSurface(info.closed.vertices, info.closed.faces), info.mesh, info.base_color)


def _try_row(obj_id: str, t: Try, sequence_file: str, c2w: np.ndarray) -> dict:
    q = t.quality
    return {"object_id": obj_id, "attempt": t.attempt, "try_index": t.try_index, "candidate": t.candidate,
            "approach": t.approach, "passed": q.passed, "reason": q.reason,
            "contacts": q.contacts,
            "num_contacts": q.contact_count, "max_penetration": q.max_penetration, "pad_distance": q.pad_distance,
            "opposition": q.opposition, "hand_rot": t.grasp.rot, "hand_pose": t.grasp.pose,
            "hand_trans": t.grasp.trans, "sequence_file": sequence_file, "input_camera": c2w.reshape(16)}


def input_camera(sequence: dict, object_id: str, rest_wrist: np.ndarray, radius: float) -> np.ndarray:
    """The canonical input camera [4, 4] of a GraspXL-format sequence dict (world frame)."""
    return camera.sequence_input_camera(sequence[object_id]["trans"][0], sequence["right_hand"]["trans"][0],
                                        rest_wrist, radius)


def _save_npy(path: Path, data: dict) -> None:
    buf = io.BytesIO()
    np.save(buf, np.array(data, dtype=object), allow_pickle=True)
    atomic.write_bytes(path, buf.getvalue())


def _hand_points(model: GraspModel, t: Try, count: int = 20000):
    with torch.no_grad():
        out = model.layer(torch.as_tensor(t.grasp.rot[None], dtype=torch.float32),
                          torch.as_tensor(t.grasp.pose[None], dtype=torch.float32), None,
                          torch.as_tensor(t.grasp.trans[None], dtype=torch.float32))
    return preview.surface_points(out.vertices[0].numpy().astype(np.float64), model.asset.faces, count, 0,
                                  SKIN)


def _object_points(obj: GraspObject, count: int = 20000):
    found = meshes.uv_texture(obj.mesh)
    uv, texture = (found[0], np.asarray(found[1].convert("RGB"))) if found else (None, None)
    return preview.surface_points(np.asarray(obj.mesh.vertices), np.asarray(obj.mesh.faces), count, 0, obj.color,
                                  uv, texture)


def _framing_camera(points: np.ndarray, approach: np.ndarray, side: bool) -> np.ndarray:
    """Camera [4, 4] framing all points, looking along the approach or from its side."""
    center = 0.5 * (points.max(axis=0) + points.min(axis=0))
    radius = float(np.linalg.norm(points - center, axis=1).max())
    view = approach
    if side:
        view = np.cross(approach, [0.0, 0.0, 1.0] if abs(approach[2]) < 0.9 else [1.0, 0.0, 0.0])
        view = 0.5 * approach + view / np.linalg.norm(view)
    eye = center + view / np.linalg.norm(view) * camera.distance_for_fov(radius, FOV_DEG, fill=0.9)
    return camera.look_at(eye, center)


def write_contact_sheet(path: Path, model: GraspModel, obj: GraspObject, tries: list[Try]) -> None:
    """PNG with the grasps of one object, each seen from along its approach and from the side."""
    base = _object_points(obj)
    columns, captions = [], []
    for t in tries:
        pts = [np.concatenate(x) for x in zip(base, _hand_points(model, t))]
        columns.append([preview.render_points(*pts, _framing_camera(pts[0], t.approach, side), SHEET_TILE, FOV_DEG)
                        for side in (False, True)])
        captions.append(f"{t.attempt}: {t.quality.contacts} {'ok' if t.quality.passed else 'fail'}")
    preview.write_contact_sheet(path, columns, captions)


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
    radius = camera.bounding_radius(obj.surface.vertices)
    rows, written = [], {}
    for k, t in enumerate(passing, start=1):
        seq = grasp_sequence(obj.object_id, t.grasp, model.open_pose(), model.asset.hands_mean, model.rest_wrist,
                             t.approach, object_trans)
        path = folder / f"mano_{k}.npy"
        _save_npy(path, seq)
        written[t.attempt] = (display_path(path, base), input_camera(seq, obj.object_id, model.rest_wrist, radius))
    for t in tries:  # a passing try is always the last of its slot
        seq_file, c2w = written[t.attempt] if t.quality.passed else ("", np.full((4, 4), np.nan))
        rows.append(_try_row(obj.object_id, t, seq_file, c2w))
    if sheet_dir is not None:
        write_contact_sheet(sheet_dir / f"{obj.object_id}.png", model, obj, finals)
    if not passing:
        common = Counter(t.quality.reason for t in finals).most_common(1)[0][0]
        return rows, f"no grasp passed after {len(tries)} tries (most often: {common})"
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
    setup = (model, settings, Path(root), dataset, base, sheet_dir, validator)
    rows = []
    for obj_rows, problem in map_ordered(_object_task, entries, workers, _init_worker, setup, desc="grasps"):
        rows += obj_rows
        if problem:
            rejects.add(*problem)
    return tables.build_table(tables.GRASP_TRIES, tables.rows_to_columns(tables.GRASP_TRIES, rows))


_WORKER: dict = {}


def _init_worker(model: GraspModel, settings: SynthSettings, root: Path, dataset: str, base: Path,
                 sheet_dir: Path | None, validator: Callable | None) -> None:
    _WORKER.update(model=model, settings=settings, root=root, dataset=dataset, base=base, sheet_dir=sheet_dir,
                   validator=validator)


def _object_task(e) -> tuple[list[dict], tuple | None]:
    """The try rows of one object (a graspxl entry) and its reject (kind, item, file, reason), if any; on one
    torch thread wherever it runs, so the bytes do not depend on the backend or the number of workers."""
    w, threads = _WORKER, torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _grasp_entry(e, w)
    finally:
        torch.set_num_threads(threads)


def _grasp_entry(e, w: dict) -> tuple[list[dict], tuple | None]:
    try:
        obj = load_grasp_object(e.object_id, e.mesh_path)
    except meshes.MeshError as exc:
        return [], ("object", e.object_id, display_path(e.mesh_path, w["base"]), str(exc))
    folder = w["root"] / w["dataset"] / e.size_class / e.object_id
    checked = dataclasses.replace(w["settings"], validate=w["validator"](obj)) if w["validator"] else w["settings"]
    obj_rows, problem = _grasp_one(w["model"], obj, folder, checked, w["base"], w["sheet_dir"])
    return obj_rows, ("object", e.object_id, display_path(e.mesh_path, w["base"]), problem) if problem else None
