"""SuperSplat's compressed 3DGS PLY layout (PlayCanvas splat-transform), decompressed to INRIA properties.

The layout: a `chunk` element (per 256 Gaussians: min/max of x, y, z and of the log-scales, optionally of the
colours r, g, b), a `vertex` element of four packed uint32 per Gaussian, and an optional `sh` element of uint8
f_rest_0.. . Positions and log-scales are 11-10-11-bit fractions of their chunk's range (x in the top bits);
the rotation is 2 bits naming the largest of rot_0..rot_3 and the other three in 10 bits each, mapped from
[-1/sqrt(2), 1/sqrt(2)]; the colour is r, g, b, opacity in 8 bits each (colour = 0.5 + 0.28209479 f_dc, a fraction
of the chunk's colour range when it has one; opacity after the sigmoid); SH coefficients are 8-bit fractions of
[-4, 4]. Decoding is vectorised with numpy.
"""

from __future__ import annotations

import numpy as np

from pipeline.splat.constants import SH_C0

CHUNK = 256  # Gaussians per chunk
_AXES = ((21, 11), (11, 10), (0, 11))  # (shift, bits) of x, y, z in an 11-10-11 word
_PACKED = ("packed_position", "packed_rotation", "packed_scale", "packed_color")


def _unorm(word: np.ndarray, shift: int, bits: int) -> np.ndarray:  # [N] uint32 -> [N] in [0, 1]
    mask = (1 << bits) - 1
    return ((word >> np.uint32(shift)) & np.uint32(mask)).astype(np.float64) / mask


def _check(chunk: np.ndarray, vertex: np.ndarray, sh: np.ndarray | None) -> None:
    """Raises ValueError when the elements do not make a compressed splat file."""
    needed = [f"{m}_{a}" for m in ("min", "max", "min_scale", "max_scale") for a in "xyz"]
    missing = [n for n in needed if n not in chunk.dtype.names] + [n for n in _PACKED if n not in vertex.dtype.names]
    if missing:
        raise ValueError(f"compressed layout without {missing}")
    if len(chunk) != -(-len(vertex) // CHUNK):
        raise ValueError(f"{len(chunk)} chunks for {len(vertex)} Gaussians (expected one per {CHUNK})")
    if sh is not None and len(sh) != len(vertex):
        raise ValueError(f"{len(sh)} rows of SH coefficients for {len(vertex)} Gaussians")


def _quaternions(word: np.ndarray) -> np.ndarray:  # [N] uint32 -> [N, 4] rot_0..rot_3
    """The largest component rebuilt from unit norm and put back in the slot the top two bits name."""
    small = np.stack([(_unorm(word, shift, 10) - 0.5) * np.sqrt(2.0) for shift in (20, 10, 0)], axis=1)
    largest = np.sqrt(np.clip(1.0 - (small**2).sum(axis=1), 0.0, None))
    which = (word >> np.uint32(30)).astype(np.int64)
    quats = np.empty((len(word), 4))
    for slot in range(4):
        pick = np.clip(slot - (slot > which), 0, 2)
        quats[:, slot] = np.where(slot == which, largest, np.take_along_axis(small, pick[:, None], 1)[:, 0])
    return quats


def _sh_values(codes: np.ndarray) -> np.ndarray:  # [N] uint8 -> [N]
    """splat-transform's dequantisation: 0 and 255 are the range's ends, others the middle of their bin."""
    fraction = np.where(codes == 0, 0.0, np.where(codes == 255, 1.0, (codes.astype(np.float64) + 0.5) / 256))
    return (fraction - 0.5) * 8.0


def decompress(chunk: np.ndarray, vertex: np.ndarray, sh: np.ndarray | None, source: str) -> np.ndarray:
    """INRIA-layout properties (a float32 structured array [N]) of a compressed file's elements.

    Raises ValueError naming source when the elements do not make a compressed splat file.
    """
    try:
        _check(chunk, vertex, sh)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    index = np.arange(len(vertex)) // CHUNK
    words = {n: vertex[n].astype(np.uint32) for n in _PACKED}

    def lerp(name_lo: str, name_hi: str, t: np.ndarray) -> np.ndarray:
        lo, hi = chunk[name_lo][index].astype(np.float64), chunk[name_hi][index].astype(np.float64)
        return lo * (1 - t) + hi * t

    columns = {}
    for axis, (shift, bits) in zip("xyz", _AXES, strict=True):
        columns[axis] = lerp(f"min_{axis}", f"max_{axis}", _unorm(words["packed_position"], shift, bits))
    for k, (channel, shift) in enumerate(zip("rgb", (24, 16, 8), strict=True)):
        value = _unorm(words["packed_color"], shift, 8)
        if f"min_{channel}" in chunk.dtype.names:
            value = lerp(f"min_{channel}", f"max_{channel}", value)
        columns[f"f_dc_{k}"] = (value - 0.5) / SH_C0
    for k, name in enumerate(sh.dtype.names if sh is not None else ()):
        columns[f"f_rest_{k}"] = _sh_values(sh[name])
    alpha = _unorm(words["packed_color"], 0, 8)
    with np.errstate(divide="ignore"):
        columns["opacity"] = np.log(alpha) - np.log1p(-alpha)  # +-inf at 0 and 1: clamped by the reader
    for k, (axis, (shift, bits)) in enumerate(zip("xyz", _AXES, strict=True)):
        columns[f"scale_{k}"] = lerp(f"min_scale_{axis}", f"max_scale_{axis}",
                                     _unorm(words["packed_scale"], shift, bits))
    quats = _quaternions(words["packed_rotation"])
    columns.update({f"rot_{k}": quats[:, k] for k in range(4)})
    out = np.empty(len(vertex), np.dtype([(n, "<f4") for n in columns]))
    for name, values in columns.items():
        out[name] = values
    return out
