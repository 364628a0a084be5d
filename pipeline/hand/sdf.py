"""Signed distance primitives used to shape the open hand asset."""

from __future__ import annotations

import numpy as np


def _length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def round_cone(p: np.ndarray, a: np.ndarray, b: np.ndarray, ra: float, rb: float) -> np.ndarray:
    """Signed distance from points p [N, 3] to a cone from a (radius ra) to b (radius rb), capped by spheres."""
    ba = b - a
    length = float(np.linalg.norm(ba))
    axis = ba / length
    pa = p - a
    t = pa @ axis
    radial = _length(pa - t[:, None] * axis)
    sin_slope = (ra - rb) / length
    cos_slope = np.sqrt(max(1.0 - sin_slope**2, 1e-12))
    # Position along the slanted side (zero at the tangent point on sphere a) picks cap or side.
    k = t * cos_slope - radial * sin_slope
    side = radial * cos_slope + t * sin_slope - ra
    cap_a = _length(pa) - ra
    cap_b = _length(p - b) - rb
    return np.where(k < 0.0, cap_a, np.where(k > length * cos_slope, cap_b, side))


def rounded_box(p: np.ndarray, center: np.ndarray, half: np.ndarray, radius: float) -> np.ndarray:
    """Signed distance from points p [N, 3] to an axis-aligned box with rounded edges."""
    q = np.abs(p - center) - (half - radius)
    outside = _length(np.maximum(q, 0.0))
    inside = np.minimum(q.max(axis=1), 0.0)
    return outside + inside - radius


def smooth_min(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum of two distance fields with blend radius k."""
    h = np.maximum(k - np.abs(a - b), 0.0) / k
    return np.minimum(a, b) - h * h * k * 0.25


def value_and_gradient(field, p: np.ndarray, eps: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """Field values [N] and central-difference gradient [N, 3] at points p [N, 3], in one field call."""
    steps = np.concatenate([np.zeros((1, 3)), eps * np.eye(3), -eps * np.eye(3)])
    values = field((p[None] + steps[:, None]).reshape(-1, 3)).reshape(7, len(p))
    return values[0], (values[1:4] - values[4:7]).T / (2 * eps)
