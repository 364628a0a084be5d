"""The render stage's work: the hand alone, then every object's views, input images and grasp views, fanned out
over the executor, with the views, view_images, hand_poses and rejects tables."""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pyarrow as pa

from pipeline.core import meshes
from pipeline.core.executor import map_ordered
from pipeline.core.rejects import Rejects, display_path
from pipeline.hand import HandLayer
from pipeline.hand.asset import HandAsset
from pipeline.render.hand_views import hand_pose_set, render_hand_views
from pipeline.render.records import pack_views, write_sheet
from pipeline.render.renderer import OBJECT, Renderer, object_mesh
from pipeline.render.views import RenderSettings, render_grasp_views, render_object_views


def _start_poses(sequences: pa.Table) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    first = sequences.filter(pa.compute.equal(sequences.column("frame"), 0)).to_pylist()
    return {r["sequence_id"]: (np.asarray(r["object_rot"]), np.asarray(r["object_trans"])) for r in first}


@dataclass
class RenderJob:
    """What a process's objects share: one renderer and hand layer, reused for every object it renders, and the
    grasps, start poses and folders."""

    renderer: Renderer
    layer: HandLayer
    asset: HandAsset
    settings: RenderSettings
    grasps: dict
    starts: dict
    out: Path
    base: Path

    def close(self) -> None:
        self.renderer.close()


def render_job(asset: HandAsset, s: RenderSettings, grasps: dict, starts: dict, out: Path, base: Path) -> RenderJob:
    """A process's renderer and hand layer, with what its objects share."""
    return RenderJob(Renderer(s.size, s.size, s.fov_deg, s.supersample), HandLayer(asset), asset, s, grasps, starts,
                     out, base)


def _render_task(job: RenderJob, obj: dict) -> tuple[list[dict], list[tuple]]:
    problems = Rejects("render")
    rows = _render_one(job.renderer, job.layer, job.asset, obj, job.grasps.get(obj["object_id"], []), job.starts,
                       job.settings, job.base, problems, job.out / "sheets" / f"{obj['object_id']}.png")
    return rows, problems.rows


def render_dataset(objects: pa.Table, grasps: pa.Table, sequences: pa.Table, asset: HandAsset, s: RenderSettings,
                   out: Path, base: Path, only: list[str] | None = None, workers: int = 1,
                   with_hand: bool = True, final_dir: Path | None = None) -> tuple:
    """Render the hand alone (unless not with_hand), then every object (or those in only) and its grasps,
    over workers processes, writing their PNGs into out/images.parquet and one sheet per object in out/sheets/.

    Returns the views, hand_poses and rejects tables; the views name the images file under final_dir (out when
    None), the folder out becomes once the stage's output set is complete. A grasp of an object the objects table
    lacks (tables of different runs) is a reject.
    """
    by_object: dict[str, list[dict]] = {}
    rejects, known = Rejects("render"), set(objects.column("object_id").to_pylist())
    for g in grasps.to_pylist():
        by_object.setdefault(g["object_id"], []).append(g)
        if g["object_id"] not in known:
            rejects.add("grasp", g["sequence_id"], "grasps.parquet", f"its object {g['object_id']!r} is not in the "
                        "objects table (the tables come from different runs: run the ingest stage again)")
    grasp_poses = np.array(grasps.column("hand_pose").to_pylist(), np.float64).reshape(-1, 45) + asset.hands_mean
    poses = hand_pose_set(asset, grasp_poses, s.hand_poses, s.heldout_every)
    rows = []
    if with_hand:
        renderer = Renderer(s.size, s.size, s.fov_deg, s.supersample)
        try:
            rows = render_hand_views(renderer, asset, poses, s.hand_views, s)
        finally:
            renderer.close()
    todo = [o for o in objects.to_pylist() if only is None or o["object_id"] in only]
    results = map_ordered(_render_task, todo, workers, partial(render_job, asset, s, by_object,
                                                               _start_poses(sequences), out, base),
                          desc="render", gpu=os.environ.get("PYOPENGL_PLATFORM") == "egl")
    for obj_rows, problems in results:
        rows += obj_rows
        for problem in problems:
            rejects.add(*problem)
    images = pack_views(rows, out / "images.parquet", base, (final_dir or out) / "images.parquet")
    return images, poses, rejects.table()


def _render_one(renderer: Renderer, layer: HandLayer, asset: HandAsset, obj: dict, grasp_rows: list[dict],
                starts: dict, s: RenderSettings, base: Path, rejects: Rejects, sheet: Path) -> list[dict]:
    """All views of one object; an object whose mesh or any of whose views cannot be rendered becomes a reject
    (whatever the failure: this is the per-object boundary), with none of its views kept."""
    object_id, path = obj["object_id"], base / obj["mesh_path"]
    try:
        mesh = meshes.load_object_mesh(obj, base)
        renderer.set_mesh(OBJECT, object_mesh(mesh, np.asarray(obj["base_color"])))
        verts = np.asarray(mesh.vertices)
        rows = render_object_views(renderer, object_id, verts, s)
        for g in grasp_rows:
            rows += render_grasp_views(renderer, layer, asset, object_id, verts, g, starts[g["sequence_id"]], s)
    except Exception as exc:  # one object's failure must not end the stage
        rejects.add("object", object_id, display_path(path, base), f"cannot render: {exc}".splitlines()[0])
        return []
    finally:
        renderer.set_mesh(OBJECT, None)
    write_sheet(sheet, rows)
    return rows
