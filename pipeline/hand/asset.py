"""The hand model's arrays, shared by the MANO file loader and the open asset."""

from __future__ import annotations

import hashlib
import io
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from pipeline.core import atomic

NUM_VERTS, NUM_FACES, NUM_JOINTS = 778, 1538, 16
MANO_PARENTS = (-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14)
_SHAPES = {
    "v_template": (NUM_VERTS, 3), "faces": (NUM_FACES, 3), "J_regressor": (NUM_JOINTS, NUM_VERTS),
    "weights": (NUM_VERTS, NUM_JOINTS), "shapedirs": (NUM_VERTS, 3, 10), "posedirs": (NUM_VERTS, 3, 135),
    "parents": (NUM_JOINTS,), "hands_mean": (45,), "hands_components": (45, 45), "tip_vertices": (5,),
}


class HandAssetError(ValueError):
    """A hand model file or array set that does not have MANO's structure."""


@dataclass(frozen=True)
class HandAsset:
    """MANO-structured arrays (metres); tip_vertices are ordered thumb, index, middle, ring, pinky."""

    name: str
    v_template: np.ndarray  # [778, 3]
    faces: np.ndarray  # [1538, 3]
    J_regressor: np.ndarray  # [16, 778]
    weights: np.ndarray  # [778, 16]
    shapedirs: np.ndarray  # [778, 3, 10]
    posedirs: np.ndarray  # [778, 3, 135]
    parents: np.ndarray  # [16]
    hands_mean: np.ndarray  # [45]
    hands_components: np.ndarray  # [45, 45], rows are components
    tip_vertices: np.ndarray  # [5]

    def __post_init__(self) -> None:
        for key, shape in _SHAPES.items():
            arr = getattr(self, key)
            if not isinstance(arr, np.ndarray) or arr.shape != shape:
                raise HandAssetError(f"{self.name}: '{key}' has shape {getattr(arr, 'shape', None)}, expected {shape}")
            if arr.dtype.kind == "f" and not np.isfinite(arr).all():
                raise HandAssetError(f"{self.name}: '{key}' holds NaN or inf values")
        if tuple(int(p) for p in self.parents) != MANO_PARENTS:
            raise HandAssetError(f"{self.name}: kinematic tree differs from MANO's")
        if self.faces.min() < 0 or self.faces.max() >= NUM_VERTS:
            raise HandAssetError(f"{self.name}: face indices out of range")

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays by name, for saving."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "name"}

    def checksum(self) -> str:
        """SHA-256 over every array, identifying the hand a result was computed with."""
        h = hashlib.sha256()
        for key, arr in sorted(self.arrays().items()):
            h.update(key.encode())
            h.update(np.ascontiguousarray(arr, dtype=np.float64 if arr.dtype.kind == "f" else np.int64).tobytes())
        return h.hexdigest()

    def rest_joints(self) -> np.ndarray:
        """The 16 rest-pose joints [16, 3] at zero shape."""
        return self.J_regressor @ self.v_template


def save_npz(asset: HandAsset, path: Path) -> None:
    """Write the asset as a pickle-free .npz, atomically."""
    buf = io.BytesIO()
    np.savez(buf, name=np.array(asset.name), **asset.arrays())
    atomic.write_bytes(Path(path), buf.getvalue())


def load_npz(path: Path) -> HandAsset:
    """Read an asset written by save_npz (no pickled objects allowed)."""
    with np.load(path, allow_pickle=False) as data:
        return HandAsset(name=str(data["name"]), **{k: data[k] for k in _SHAPES})
