"""Bounds on what ingest reads: files checked before they are opened, sizes and physical ranges after."""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class InputLimits:
    """Caps on one input item; an item past one is rejected with the cap's params key."""

    max_file_mb: float = 128.0  # any mesh or sequence file
    max_frames: int = 100_000  # frames per sequence (GraspXL's hold a few hundred)
    max_faces: int = 2_000_000  # faces per mesh (YCB's google_512k holds 512k)
    max_extent_m: float = 5.0  # an object's largest side, in metres after unit scaling
    max_translation_m: float = 100.0  # |hand or object translation| in any frame
    max_angle_rad: float = 12.6  # |axis-angle component| of any rotation (4 pi)


DEFAULT_LIMITS = InputLimits()


def file_problem(path: Path, root: Path, limits: InputLimits) -> str | None:
    """Why path may not be opened (not a regular file, a link out of root, over the size cap), or None."""
    try:
        info = os.stat(path)  # follows links without opening anything, so a FIFO cannot block
    except OSError as exc:
        return f"cannot be read: {exc.strerror}"
    if not stat.S_ISREG(info.st_mode):
        return "not a regular file (a FIFO, a device or a folder)"
    if not Path(os.path.realpath(path)).is_relative_to(os.path.realpath(root)):
        return "a link that leads out of the dataset root"
    if info.st_size > limits.max_file_mb * 2**20:
        return f"{info.st_size / 2**20:.0f} MB, over ingest.max_file_mb={limits.max_file_mb:g}"
    return None


def range_problem(values: np.ndarray, limit: float, key: str, unit: str) -> str | None:
    """Why float32 values are unusable (NaN or inf, or past limit), or None."""
    if not np.isfinite(values).all():
        return "holds NaN or infinite values (as float32)"
    peak = float(np.abs(values).max()) if values.size else 0.0
    if peak > limit:
        return f"reaches {peak:.3g} {unit}, over ingest.{key}={limit:g}"
    return None
