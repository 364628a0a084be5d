"""Viewpoints and intrinsics for renders (OpenCV camera-to-world, pixel centres at +0.5)."""

from __future__ import annotations

import numpy as np

from pipeline.core.camera import look_at


def intrinsics(width: int, height: int, fov_deg: float) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) of a pinhole camera with the given vertical field of view, centred."""
    f = 0.5 * height / np.tan(np.deg2rad(fov_deg) / 2)
    return f, f, width / 2, height / 2


def fibonacci_directions(count: int, upper_only: bool) -> np.ndarray:
    """count unit directions [count, 3] spread evenly on the sphere (or the upper hemisphere, z >= 0)."""
    i = np.arange(count) + 0.5
    z = 1 - i / count if upper_only else 1 - 2 * i / count
    theta = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(np.clip(1 - z * z, 0, 1))
    return np.stack([r * np.cos(theta), r * np.sin(theta), z], axis=1)


def orbit(center: np.ndarray, radius: float, count: int, upper_only: bool = True) -> np.ndarray:
    """Cameras [count, 4, 4] on a sphere of radius around center, all looking at it."""
    return np.stack([look_at(center + radius * d, center) for d in fibonacci_directions(count, upper_only)])
