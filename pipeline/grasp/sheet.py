"""The contact sheet of an object's grasps, for people to check: each grasp seen along its approach and from the
side, drawn as shaded surface points."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from pipeline.core import camera, meshes, preview
from pipeline.grasp.optimize import GraspModel
from pipeline.grasp.synthesize import Try
from pipeline.grasp.target import GraspObject
from pipeline.render.skin import SKIN

FOV_DEG = camera.INPUT_FOV_DEG
SHEET_TILE = 160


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
        pts = [np.concatenate(x) for x in zip(base, _hand_points(model, t), strict=True)]
        columns.append([preview.render_points(*pts, _framing_camera(pts[0], t.approach, side), SHEET_TILE, FOV_DEG)
                        for side in (False, True)])
        captions.append(f"{t.attempt}: {t.quality.contacts} {'ok' if t.quality.passed else 'fail'}")
    preview.write_contact_sheet(path, columns, captions)
