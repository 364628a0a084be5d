"""Seeded procedural textures (RGB uint8 images) for the generated objects."""

from __future__ import annotations

import colorsys

import numpy as np

PATTERNS = ("stripes", "checker", "dots", "marble", "label")


def palette(rng: np.random.Generator, count: int) -> np.ndarray:
    """count distinct saturated colours [count, 3] in [0, 1] with spread-out hues."""
    hues = (rng.uniform() + np.arange(count) / count + rng.uniform(-0.05, 0.05, count)) % 1.0
    return np.array([colorsys.hsv_to_rgb(h, rng.uniform(0.45, 0.9), rng.uniform(0.55, 0.95)) for h in hues])


def _smooth_noise(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """Bilinearly upsampled random lattice noise [size, size] in [0, 1], tiling in u."""
    lattice = rng.uniform(size=(cells + 1, cells + 1))
    lattice[:, -1] = lattice[:, 0]
    x = np.linspace(0, cells, size, endpoint=False)
    i = np.floor(x).astype(int)
    f = x - i
    rows = lattice[i] * (1 - f)[:, None] + lattice[i + 1] * f[:, None]
    return rows[:, i] * (1 - f)[None] + rows[:, i + 1] * f[None]


def texture(pattern: str, rng: np.random.Generator, size: int = 256) -> np.ndarray:
    """An RGB texture [size, size, 3] uint8 of the named pattern."""
    cols = palette(rng, 3)
    v, u = np.meshgrid(np.arange(size) / size, np.arange(size) / size, indexing="ij")
    if pattern == "stripes":
        k = rng.integers(3, 9)
        mask = (np.floor((v + 0.3 * u * rng.choice([0, 1])) * k * 2) % 2).astype(int)
    elif pattern == "checker":
        k = rng.integers(4, 10)
        mask = ((np.floor(u * k) + np.floor(v * k)) % 2).astype(int)
    elif pattern == "dots":
        k = rng.integers(5, 11)
        d = np.hypot((u * k) % 1 - 0.5, (v * k) % 1 - 0.5)
        mask = (d < rng.uniform(0.2, 0.4)).astype(int) + (d < 0.12).astype(int)
    elif pattern == "marble":
        n = _smooth_noise(rng, size, 6) + 0.5 * _smooth_noise(rng, size, 16)
        mask = np.digitize(n, [0.55, 0.95])
    elif pattern == "label":
        lo, hi = sorted(rng.uniform(0.25, 0.75, 2))
        mask = ((v > lo) & (v < hi)).astype(int) + ((v > lo) & (v < hi) & (np.floor(u * 24) % 3 == 0)).astype(int)
    else:
        raise ValueError(f"unknown texture pattern {pattern!r}; choose from {PATTERNS}")
    shade = 0.92 + 0.08 * _smooth_noise(rng, size, 8)
    img = cols[np.clip(mask, 0, 2)] * shade[..., None]
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8)
