"""Rendered views in storage: deterministic PNG encodings (8-bit RGB, 16-bit depth in 0.1 mm, 8-bit labels)
packed in view_images Parquet files, and views-table rows loaded back as posed images."""

from __future__ import annotations

import functools
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from PIL import Image
from torch import Tensor

from pipeline.core import atomic, tables
from pipeline.core.camera import row_cameras

DEPTH_UNIT_M = 1e-4  # stored depth = round(depth / 0.1 mm); 0 means no surface; max about 6.5 m
ROW_GROUP_VIEWS = 64  # views per row group: reading a few views decodes little more than those


def rgb_png(rgb: np.ndarray) -> bytes:
    """An 8-bit RGB image [H, W, 3] as PNG bytes."""
    return atomic.png_bytes(rgb.astype(np.uint8, copy=False))


def depth_png(depth: np.ndarray) -> bytes:
    """Depth [H, W] in metres as 16-bit PNG bytes in units of DEPTH_UNIT_M."""
    return atomic.png_bytes(np.clip(np.round(depth / DEPTH_UNIT_M), 0, 65535).astype(np.uint16))


def labels_png(labels: np.ndarray) -> bytes:
    """8-bit labels [H, W] (0 background, 1 object, 2 hand) as PNG bytes."""
    return atomic.png_bytes(labels.astype(np.uint8, copy=False))


def decode_rgb(png: bytes) -> np.ndarray:
    """RGB uint8 [H, W, 3] from PNG bytes."""
    with Image.open(io.BytesIO(png)) as img:
        return np.asarray(img.convert("RGB"))


def decode_depth(png: bytes) -> np.ndarray:
    """Depth in metres [H, W] from depth_png's bytes."""
    with Image.open(io.BytesIO(png)) as img:
        return np.asarray(img, dtype=np.float64) * DEPTH_UNIT_M


def decode_labels(png: bytes) -> np.ndarray:
    """Labels uint8 [H, W] from labels_png's bytes."""
    with Image.open(io.BytesIO(png)) as img:
        return np.asarray(img, dtype=np.uint8)


def write_images(rows: list[dict], path: Path) -> None:
    """view_images rows as one Parquet file (atomic), sorted, ROW_GROUP_VIEWS views per row group."""
    table = tables.build_table(tables.VIEW_IMAGES, tables.rows_to_columns(tables.VIEW_IMAGES, rows))
    tables.write_table(table, path, row_group_size=ROW_GROUP_VIEWS)


@functools.lru_cache(maxsize=64)
def _locations(path: str, stamp: tuple[int, int, int]) -> dict[str, tuple[int, int]]:
    """view id -> (row group, row) in one view_images file; stamp (inode, mtime, size) renews it when the file is
    replaced (writes are atomic renames: a new inode)."""
    parquet = pq.ParquetFile(path)
    return {view_id: (group, row) for group in range(parquet.num_row_groups)
            for row, view_id in enumerate(parquet.read_row_group(group, columns=["view_id"]).column(0).to_pylist())}


def read_pngs(rows: list[dict], base: Path, column: str = "image") -> list[bytes]:
    """The PNG bytes in column (image, depth or mask) of views-table rows, in their order."""
    return [png["bytes"] for png in read_images(rows, base, column)]


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) from a PNG's header, without decoding it; (0, 0) when data is not a PNG."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return 0, 0
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def _check_size(png: dict, row: dict, path: str) -> None:
    """Refuse a PNG whose size is not its views-table row's (an images file from another run)."""
    if "width" in row and png_size(png["bytes"]) != (row["width"], row["height"]):
        width, height = png_size(png["bytes"])
        raise ValueError(f"{path}: view {row['view_id']!r} is {width}x{height} px, its views table says "
                         f"{row['width']}x{row['height']} (the images and the table come from different runs: run "
                         "the render stage again)")


def read_images(rows: list[dict], base: Path, column: str = "image") -> list[dict]:
    """The {bytes, path} structs in column (image, depth or mask) of views-table rows, in their order; raises
    FileNotFoundError or KeyError naming the images file that lacks a view, ValueError for one of another size."""
    if column not in tables.IMAGE_COLUMNS:
        raise ValueError(f"no image column {column!r}: one of {', '.join(tables.IMAGE_COLUMNS)}")
    wanted: dict[tuple[str, int], list[tuple[int, int]]] = {}
    for k, r in enumerate(rows):
        path = Path(base) / r["images_file"]
        stat = path.stat()
        where = _locations(str(path), (stat.st_ino, stat.st_mtime_ns, stat.st_size)).get(r["view_id"])
        if where is None:
            raise KeyError(f"{path}: no view {r['view_id']!r} (run the render stage again)")
        wanted.setdefault((str(path), where[0]), []).append((k, where[1]))
    out: list[dict] = [{}] * len(rows)
    for (path, group), items in wanted.items():
        structs = pq.ParquetFile(path).read_row_group(group, columns=[column]).column(0)
        for k, row in items:
            out[k] = structs[row].as_py()
            _check_size(out[k], rows[k], path)
    return out


@dataclass(frozen=True)
class Views:
    """Posed images of one scene."""

    images: Tensor  # [V, H, W, 3] in [0, 1]
    viewmats: Tensor  # [V, 4, 4] world-to-camera, OpenCV axes
    Ks: Tensor  # [V, 3, 3]

    def __len__(self) -> int:
        return self.images.shape[0]

    @property
    def size(self) -> tuple[int, int]:  # (width, height)
        return self.images.shape[2], self.images.shape[1]


def load_views(rows: list[dict], base: Path) -> tuple[Views, np.ndarray]:
    """Images, cameras and depth maps [V, H, W] (metres) of views-table rows."""
    images = np.stack([decode_rgb(png) for png in read_pngs(rows, base, "image")])
    depths = np.stack([decode_depth(png) for png in read_pngs(rows, base, "depth")])
    c2w, Ks = row_cameras(rows)
    views = Views(images=torch.as_tensor(images, dtype=torch.float32) / 255,
                  viewmats=torch.as_tensor(np.linalg.inv(c2w), dtype=torch.float32),
                  Ks=torch.as_tensor(Ks, dtype=torch.float32))
    return views, depths
