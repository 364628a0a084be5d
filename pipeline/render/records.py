"""Writing one rendered view's files and building its views-table row."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from pipeline.core import preview, views
from pipeline.core.rejects import display_path
from pipeline.render.cameras import intrinsics
from pipeline.render.renderer import Frame


def write_view(frame: Frame, out: Path, view_id: str, base: Path) -> dict:
    """Write <view_id>_{rgb,depth,mask}.png into out; returns their paths for the views table."""
    paths = {k: out / f"{view_id}_{k}.png" for k in ("rgb", "depth", "mask")}
    views.write_rgb(paths["rgb"], frame.rgb)
    views.write_depth(paths["depth"], frame.depth)
    views.write_labels(paths["mask"], frame.labels)
    return {"image_path": display_path(paths["rgb"], base), "depth_path": display_path(paths["depth"], base),
            "mask_path": display_path(paths["mask"], base)}


def view_row(view_id: str, kind: str, object_id: str | None, grasp_id: str | None, split: str, c2w: np.ndarray,
             files: dict, s, pose_id: int | None = None) -> dict:
    """A views-table row; s carries size and fov_deg."""
    return {"view_id": view_id, "kind": kind, "object_id": object_id, "grasp_id": grasp_id, "pose_id": pose_id,
            "split": split,
            **files, "width": s.size, "height": s.size, "intrinsics": intrinsics(s.size, s.size, s.fov_deg),
            "camera_to_world": c2w.reshape(16)}


def write_sheet(path: Path, rows: list[dict], base: Path, per_kind: int = 4) -> None:
    """A PNG for people: the first views of each kind among rows, side by side with their kind below."""
    picked = []
    for kind in ("object", "input", "grasp", "hand"):
        picked += [r for r in rows if r["kind"] == kind][:per_kind]
    if not picked:
        return
    tiles = [[np.asarray(Image.open(base / r["image_path"]).convert("RGB"))] for r in picked]
    preview.write_contact_sheet(path, tiles, [r["kind"] for r in picked])
