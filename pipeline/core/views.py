"""Rendered views on disk: deterministic encodings (8-bit RGB, 16-bit depth in 0.1 mm, 8-bit labels, all PNG)
and loading views-table rows back as posed images."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from PIL import Image
from torch import Tensor

from pipeline.core import atomic
from pipeline.core.camera import row_cameras

DEPTH_UNIT_M = 1e-4  # stored depth = round(depth / 0.1 mm); 0 means no surface; max about 6.5 m


def write_rgb(path: Path, rgb: np.ndarray) -> None:
    """An 8-bit RGB image [H, W, 3] as PNG."""
    atomic.write_png(path, rgb.astype(np.uint8, copy=False))


def write_depth(path: Path, depth: np.ndarray) -> None:
    """Depth [H, W] in metres as a 16-bit PNG in units of DEPTH_UNIT_M."""
    atomic.write_png(path, np.clip(np.round(depth / DEPTH_UNIT_M), 0, 65535).astype(np.uint16))


def write_labels(path: Path, labels: np.ndarray) -> None:
    """8-bit labels [H, W] (0 background, 1 object, 2 hand) as PNG."""
    atomic.write_png(path, labels.astype(np.uint8, copy=False))


def read_depth(path: Path) -> np.ndarray:
    """Depth in metres [H, W] from write_depth's PNG."""
    with Image.open(path) as img:
        return np.asarray(img, dtype=np.float64) * DEPTH_UNIT_M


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
    images = np.stack([np.asarray(Image.open(base / r["image_path"]).convert("RGB")) for r in rows])
    depths = np.stack([read_depth(base / r["depth_path"]) for r in rows])
    c2w, Ks = row_cameras(rows)
    views = Views(images=torch.as_tensor(images, dtype=torch.float32) / 255,
                  viewmats=torch.as_tensor(np.linalg.inv(c2w), dtype=torch.float32),
                  Ks=torch.as_tensor(Ks, dtype=torch.float32))
    return views, depths
