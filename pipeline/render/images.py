"""Deterministic image encodings: 8-bit RGB, 16-bit depth in 0.1 mm, 8-bit labels, all PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from pipeline import atomic

DEPTH_UNIT_M = 1e-4  # stored depth = round(depth / 0.1 mm); 0 means no surface; max about 6.5 m


def write_rgb(path: Path, rgb: np.ndarray) -> None:
    atomic.write_png(path, rgb.astype(np.uint8, copy=False))


def write_depth(path: Path, depth: np.ndarray) -> None:
    """Depth [H, W] in metres as a 16-bit PNG in units of DEPTH_UNIT_M."""
    atomic.write_png(path, np.clip(np.round(depth / DEPTH_UNIT_M), 0, 65535).astype(np.uint16))


def write_labels(path: Path, labels: np.ndarray) -> None:
    atomic.write_png(path, labels.astype(np.uint8, copy=False))


def read_depth(path: Path) -> np.ndarray:
    """Depth in metres [H, W] from write_depth's PNG."""
    with Image.open(path) as img:
        return np.asarray(img, dtype=np.float64) * DEPTH_UNIT_M
