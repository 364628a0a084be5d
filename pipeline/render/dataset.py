"""Render every view later stages need: object views, grasp views and each grasp's input image."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch
import trimesh
from scipy.spatial.transform import Rotation

from pipeline import camera, ids, tables
from pipeline.executor import map_ordered
from pipeline.hand import HandLayer
from pipeline.hand.asset import HandAsset
from pipeline.ingest import meshes
from pipeline.ingest.dataset import Rejects, display_path
from pipeline.render.cameras import orbit
from pipeline.render.hand_views import hand_pose_set, render_hand_views
from pipeline.render.records import view_row, write_sheet, write_view
from pipeline.render.renderer import HAND, OBJECT, Renderer, object_mesh
from pipeline.render.skin import skin_colors

log = logging.getLogger("grasplat.render")


@dataclass(frozen=True)
class RenderSettings:
    """Sizes and counts; the paper used 200 object views at 512 px."""

    size: int = 128
    fov_deg: float = camera.INPUT_FOV_DEG
    object_views: int = 64
    supersample: int = 2  # s x s samples per pixel, averaged: anti-aliased images (OSMesa has no MSAA)
    heldout_every: int = 8  # every n-th object view (and hand pose) is held out for evaluation
    grasp_views: int = 8  # the predefined viewpoints the photometric loss samples from
    input_views: int = 4  # input images per grasp: the canonical one, then jittered cameras (training augmentation)
    hand_poses: int = 12  # poses of the hand alone: open, grasp poses, then synergy samples
    hand_views: int = 6  # views of each hand pose


def hand_mesh(layer: HandLayer, asset: HandAsset, grasp: dict) -> trimesh.Trimesh:
    """The hand of a grasps-table row, posed in the object's frame."""
    def t(key):
        return torch.as_tensor(np.asarray(grasp[key], np.float32))[None]

    with torch.no_grad():
        verts = layer(t("hand_rot"), t("hand_pose"), t("betas"), t("hand_trans")).vertices[0].numpy()
    return trimesh.Trimesh(verts, asset.faces, vertex_colors=skin_colors(asset), process=False)


def input_camera_in_object_frame(grasp: dict, start_rot: np.ndarray, start_trans: np.ndarray) -> np.ndarray:
    """The grasp's world-frame input camera expressed in the object's frame at the sequence start."""
    to_world = np.eye(4)
    to_world[:3, :3] = Rotation.from_rotvec(start_rot).as_matrix()
    to_world[:3, 3] = start_trans
    return np.linalg.inv(to_world) @ np.asarray(grasp["input_camera"], np.float64).reshape(4, 4)


def input_cameras(grasp: dict, start_pose: tuple, count: int) -> list[tuple[str, np.ndarray]]:
    """(kind, camera-to-object [4, 4]): the canonical input camera, then count - 1 jittered about the object,
    seeded by the grasp id."""
    c2w = input_camera_in_object_frame(grasp, *start_pose)
    rng = np.random.default_rng(ids.stable_hash(grasp["sequence_id"]))
    return [("input", c2w)] + [("input_aug", camera.jitter_camera(c2w, np.zeros(3), rng)) for _ in range(count - 1)]


def render_object_views(renderer: Renderer, object_id: str, vertices: np.ndarray, s: RenderSettings, out: Path,
                        base: Path) -> list[dict]:
    """Views of the object alone on a sphere around it (the scene holds the object only)."""
    radius = camera.distance_for_fov(camera.bounding_radius(vertices), s.fov_deg, fill=0.8)
    rows = []
    for k, c2w in enumerate(orbit(np.zeros(3), radius, s.object_views, upper_only=False)):
        view_id = f"{object_id}-object-{k:03d}"
        split = "test" if (k % s.heldout_every) == s.heldout_every - 1 else "train"
        rows.append(view_row(view_id, "object", object_id, None, split, c2w,
                         write_view(renderer.render(c2w), out, view_id, base), s))
    return rows


def render_grasp_views(renderer: Renderer, layer: HandLayer, asset: HandAsset, object_id: str, vertices: np.ndarray,
                       grasp: dict, start_pose: tuple, s: RenderSettings, out: Path, base: Path) -> list[dict]:
    """The input images (object alone: the canonical camera, then jittered ones) and hand + object from the
    predefined viewpoints."""
    grasp_id = grasp["sequence_id"]
    stem = grasp_id.replace("/", "-")
    renderer.set_mesh(HAND, None)
    rows = []
    for k, (kind, c2w) in enumerate(input_cameras(grasp, start_pose, s.input_views)):
        view_id = f"{stem}-input" + (f"-{k:02d}" if k else "")
        rows.append(view_row(view_id, kind, object_id, grasp_id, "train", c2w,
                             write_view(renderer.render(c2w), out, view_id, base), s))
    renderer.set_mesh(HAND, hand_mesh(layer, asset, grasp))
    radius = camera.distance_for_fov(camera.bounding_radius(vertices) + 0.1, s.fov_deg, fill=0.9)
    for k, view in enumerate(orbit(np.zeros(3), radius, s.grasp_views, upper_only=True)):
        view_id = f"{stem}-view-{k:02d}"
        rows.append(view_row(view_id, "grasp", object_id, grasp_id, "train", view,
                         write_view(renderer.render(view), out, view_id, base), s))
    renderer.set_mesh(HAND, None)
    return rows


def _start_poses(sequences: pa.Table) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    first = sequences.filter(pa.compute.equal(sequences.column("frame"), 0)).to_pylist()
    return {r["sequence_id"]: (np.asarray(r["object_rot"]), np.asarray(r["object_trans"])) for r in first}


_WORKER: dict = {}


def _init_worker(asset: HandAsset, s: RenderSettings, grasps: dict, starts: dict, out: Path, base: Path) -> None:
    """Per process: one renderer and hand layer, reused for every object the process renders."""
    _WORKER.update(renderer=Renderer(s.size, s.size, s.fov_deg, s.supersample), layer=HandLayer(asset), asset=asset,
                   settings=s, grasps=grasps, starts=starts, out=out, base=base)


def _render_task(obj: dict) -> tuple[list[dict], list[tuple]]:
    w = _WORKER
    problems = Rejects("render")
    rows = _render_one(w["renderer"], w["layer"], w["asset"], obj, w["grasps"].get(obj["object_id"], []),
                       w["starts"], w["settings"], w["out"] / "images" / obj["object_id"], w["base"], problems,
                       w["out"] / "sheets" / f"{obj['object_id']}.png")
    return rows, problems.rows


def render_dataset(objects: pa.Table, grasps: pa.Table, sequences: pa.Table, asset: HandAsset, s: RenderSettings,
                   out: Path, base: Path, only: list[str] | None = None, workers: int = 1,
                   with_hand: bool = True) -> tuple:
    """Render the hand alone (unless not with_hand), then every object (or those in only) and its grasps,
    over workers processes, into out/images/<object>/ (the hand into out/images/hand/), with one sheet per
    object in out/sheets/.

    Returns the views, hand_poses and rejects tables.
    """
    by_object: dict[str, list[dict]] = {}
    for g in grasps.to_pylist():
        by_object.setdefault(g["object_id"], []).append(g)
    grasp_poses = np.array(grasps.column("hand_pose").to_pylist(), np.float64).reshape(-1, 45) + asset.hands_mean
    poses = hand_pose_set(asset, grasp_poses, s.hand_poses, s.heldout_every)
    rows = []
    if with_hand:
        renderer = Renderer(s.size, s.size, s.fov_deg, s.supersample)
        try:
            rows = render_hand_views(renderer, asset, poses, s.hand_views, s, out / "images" / "hand", base)
        finally:
            renderer.close()
    todo = [o for o in objects.to_pylist() if only is None or o["object_id"] in only]
    results = map_ordered(_render_task, todo, workers, _init_worker,
                          (asset, s, by_object, _start_poses(sequences), out, base), desc="render",
                          gpu=os.environ.get("PYOPENGL_PLATFORM") == "egl")
    if "renderer" in _WORKER:  # the work ran in this process
        _WORKER.pop("renderer").close()
    rejects = Rejects("render")
    for obj_rows, problems in results:
        rows += obj_rows
        for problem in problems:
            rejects.add(*problem)
    return tables.build_table(tables.VIEWS, tables.rows_to_columns(tables.VIEWS, rows)), poses, rejects.table()


def _render_one(renderer: Renderer, layer: HandLayer, asset: HandAsset, obj: dict, grasp_rows: list[dict],
                starts: dict, s: RenderSettings, out: Path, base: Path, rejects: Rejects, sheet: Path) -> list[dict]:
    """All views of one object; a mesh that cannot be rendered becomes a reject."""
    object_id, path = obj["object_id"], base / obj["mesh_path"]
    try:
        mesh = meshes.load_object_mesh(obj, base)
        renderer.set_mesh(OBJECT, object_mesh(mesh, np.asarray(obj["base_color"])))
    except (meshes.MeshError, ValueError, OSError) as exc:
        rejects.add("object", object_id, display_path(path, base), f"cannot render: {exc}")
        return []
    verts = np.asarray(mesh.vertices)
    rows = render_object_views(renderer, object_id, verts, s, out, base)
    for g in grasp_rows:
        rows += render_grasp_views(renderer, layer, asset, object_id, verts, g, starts[g["sequence_id"]], s, out, base)
    renderer.set_mesh(OBJECT, None)
    write_sheet(sheet, rows, base)
    return rows
