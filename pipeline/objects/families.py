"""Graspable shape families (5-25 cm) for the embedded default, each drawn from a seeded generator."""

from __future__ import annotations

from typing import Callable

import numpy as np

from pipeline.objects.surfaces import UVMesh, box, concat, moved, revolve, rounded_box, sweep


def _polyline(points: list[tuple[float, float]], step: float = 0.006) -> np.ndarray:
    """Resample a profile [K, 2] so no segment is longer than step, keeping its corners."""
    pts = np.asarray(points, dtype=np.float64)
    out = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        out += [a + (b - a) * t for t in np.arange(1, n + 1) / n]
    return np.array(out)


def _arc(center: tuple[float, float], radius: float, start: float, stop: float, n: int) -> list:
    return [(center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)) for t in np.linspace(start, stop, n)]


def _shoulder(r: float, neck: float, start: float, stop: float, n: int) -> list:
    """A bottle's shoulder profile: n (radius, height) points easing from radius r at start to neck at stop."""
    return [(neck + (r - neck) * (1 + np.cos(t)) / 2, start + (stop - start) * t / np.pi)
            for t in np.linspace(0, np.pi, n)]


def make_box(rng: np.random.Generator) -> UVMesh:
    return box(np.array([rng.uniform(0.04, 0.09), rng.uniform(0.04, 0.10), rng.uniform(0.06, 0.20)]))


def make_cylinder(rng: np.random.Generator) -> UVMesh:
    r, h = rng.uniform(0.02, 0.045), rng.uniform(0.06, 0.20)
    return revolve(_polyline([(0, 0), (r, 0), (r, h), (0, h)], step=0.01))


def make_bottle(rng: np.random.Generator) -> UVMesh:
    r, h = rng.uniform(0.025, 0.042), rng.uniform(0.15, 0.25)
    neck, body = rng.uniform(0.010, 0.016), h * rng.uniform(0.55, 0.65)
    shoulder = _shoulder(r, neck, body, h * 0.82, 9)
    return revolve(_polyline([(0, 0), (r, 0), (r, body)] + shoulder + [(neck, h), (0, h)], step=0.012))


def make_mug(rng: np.random.Generator) -> UVMesh:
    r, h, wall = rng.uniform(0.035, 0.045), rng.uniform(0.08, 0.11), 0.005
    body = revolve(_polyline([(0, 0), (r, 0), (r, h), (r - wall, h), (r - wall, wall), (0, wall)], step=0.01))
    grip = rng.uniform(0.025, 0.032)
    t = np.linspace(-np.pi / 2, np.pi / 2, 14)
    path = np.stack([r - 0.002 + grip * np.cos(t), np.zeros_like(t), h / 2 + 0.6 * grip * np.sin(t)], 1)
    return concat([body, sweep(path, 0.006, 12)])


def make_sphere(rng: np.random.Generator) -> UVMesh:
    r = rng.uniform(0.03, 0.05)
    return revolve(np.array(_arc((0.0, 0.0), r, -np.pi / 2, np.pi / 2, 20)), segments=40)


def make_torus(rng: np.random.Generator) -> UVMesh:
    ring, tube = rng.uniform(0.035, 0.06), rng.uniform(0.010, 0.018)
    return revolve(np.array(_arc((ring, 0.0), tube, -np.pi, np.pi, 21)), segments=48)


def _open_vessel(outer: list[tuple[float, float]], wall: float) -> UVMesh:
    """A revolved vessel open at the top: outer profile [(radius, height)] from the base centre to the rim,
    the inside offset by wall (radially and from the floor)."""
    inner = [(max(r - wall, 0.0), max(z, wall)) for r, z in reversed(outer[1:])]
    return revolve(_polyline(outer + inner + [(0.0, wall)], step=0.008))


def _loop_handle(x: float, z: float, size: float, side: float) -> UVMesh:
    """A vertical half-ring handle of span size on the wall at radius x, height z, on the side +x (1) or -x (-1)."""
    t = np.linspace(-np.pi / 2, np.pi / 2, 12)
    path = np.stack([side * (x - 0.002 + size * np.cos(t)), np.zeros_like(t), z + 0.6 * size * np.sin(t)], 1)
    return sweep(path, 0.005, 10)


def make_pot(rng: np.random.Generator) -> UVMesh:
    r, h = rng.uniform(0.035, 0.045), rng.uniform(0.07, 0.10)
    body = _open_vessel([(0.0, 0.0), (r, 0.0), (r, h)], 0.005)
    size = rng.uniform(0.015, 0.02)
    return concat([body, _loop_handle(r, 0.75 * h, size, 1.0), _loop_handle(r, 0.75 * h, size, -1.0)])


def make_bowl(rng: np.random.Generator) -> UVMesh:
    rim, h = rng.uniform(0.035, 0.045), rng.uniform(0.045, 0.06)
    base = rim * rng.uniform(0.6, 0.75)
    curve = [(base + (rim - base) * np.sin(t), h * (1 - np.cos(t))) for t in np.linspace(0, np.pi / 2, 8)]
    return _open_vessel([(0.0, 0.0)] + curve, 0.005)


def make_spray(rng: np.random.Generator) -> UVMesh:
    r, h = rng.uniform(0.028, 0.04), rng.uniform(0.14, 0.20)
    neck, body = 0.012, h * rng.uniform(0.6, 0.7)
    shoulder = _shoulder(r, neck, body, h, 7)
    bottle = revolve(_polyline([(0, 0), (r, 0), (r, body)] + shoulder + [(neck, h), (0, h)], step=0.012))
    head = moved(box(np.array([rng.uniform(0.035, 0.045), 0.025, 0.03]), 3), [0.008, 0.0, h + 0.012])
    return concat([bottle, head])


def make_rounded_box(rng: np.random.Generator) -> UVMesh:
    extents = np.array([rng.uniform(0.04, 0.09), rng.uniform(0.04, 0.10), rng.uniform(0.06, 0.20)])
    return rounded_box(extents, rng.uniform(0.006, 0.4 * extents[:2].min() / 2))


FAMILIES: dict[str, Callable[[np.random.Generator], UVMesh]] = {
    "box": make_box, "cylinder": make_cylinder, "bottle": make_bottle,
    "mug": make_mug, "sphere": make_sphere, "torus": make_torus,
    "pot": make_pot, "bowl": make_bowl, "spray": make_spray, "roundbox": make_rounded_box,
}
DEFAULT_FAMILIES = ("box", "cylinder", "bottle", "mug", "sphere", "torus")  # the embedded default's, in its order
