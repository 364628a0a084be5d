"""One rendered view's PNGs and its views-table row, and the rows written as the views and view_images tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa

from pipeline.core import preview, tables, views
from pipeline.core.rejects import display_path
from pipeline.render.cameras import intrinsics
from pipeline.render.renderer import Frame


def encode_view(frame: Frame, view_id: str, folder: str) -> dict:
    """The frame's PNGs as Hugging Face Image structs, named <folder>/<view_id>_{rgb,depth,mask}.png."""
    pngs = {"image": views.rgb_png(frame.rgb), "depth": views.depth_png(frame.depth),
            "mask": views.labels_png(frame.labels)}
    names = {"image": "rgb", "depth": "depth", "mask": "mask"}
    return {c: {"bytes": png, "path": f"{folder}/{view_id}_{names[c]}.png"} for c, png in pngs.items()}


def view_row(view_id: str, kind: str, object_id: str | None, grasp_id: str | None, split: str, c2w: np.ndarray,
             pngs: dict, s, pose_id: int | None = None) -> dict:
    """A views-table row with its PNGs under "pngs" (split_rows separates them); s carries size and fov_deg."""
    return {"view_id": view_id, "kind": kind, "object_id": object_id, "grasp_id": grasp_id, "pose_id": pose_id,
            "split": split, "pngs": pngs, "width": s.size, "height": s.size,
            "intrinsics": intrinsics(s.size, s.size, s.fov_deg), "camera_to_world": c2w.reshape(16)}


def split_rows(rows: list[dict], images_file: str) -> tuple[list[dict], list[dict]]:
    """(views rows pointing at images_file, view_images rows) from view_row's rows."""
    view_rows = [{k: v for k, v in r.items() if k != "pngs"} | {"images_file": images_file} for r in rows]
    image_rows = [{k: r[k] for k in ("view_id", "kind", "object_id", "grasp_id", "split")} | r["pngs"] for r in rows]
    return view_rows, image_rows


def pack_views(rows: list[dict], images_file: Path, base: Path, named: Path | None = None) -> pa.Table:
    """The views table of view_row's rows, their PNGs written to images_file (view_images Parquet), which the
    table names as named (images_file when None)."""
    view_rows, image_rows = split_rows(rows, display_path(named or images_file, base))
    views.write_images(image_rows, images_file)
    return tables.build_table(tables.VIEWS, tables.rows_to_columns(tables.VIEWS, view_rows))


def write_sheet(path: Path, rows: list[dict], per_kind: int = 4) -> None:
    """A PNG for people: the first views of each kind among view_row's rows, side by side with their kind below."""
    picked = []
    for kind in ("object", "input", "grasp", "hand"):
        picked += [r for r in rows if r["kind"] == kind][:per_kind]
    if not picked:
        return
    tiles = [[views.decode_rgb(r["pngs"]["image"]["bytes"])] for r in picked]
    preview.write_contact_sheet(path, tiles, [r["kind"] for r in picked])
