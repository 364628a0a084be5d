"""The hand model's arrays, shared by the MANO file loader and the open asset."""

from __future__ import annotations

import functools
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

    @functools.cached_property
    def sealed_faces(self) -> np.ndarray:  # [F + C, 3]
        """The faces and the wrist cap: a closed surface, so that no view sees into the hand through the wrist
        (computed once per asset)."""
        return np.concatenate([self.faces, wrist_cap(self.faces, self.v_template)])


def boundary_loops(faces: np.ndarray) -> list[list[int]]:  # [F, 3]
    """The vertex loops of the edges that only one face uses, each in its faces' edge direction."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]).tolist()
    present = set(map(tuple, edges))
    following: dict[int, int] = {}
    for a, b in edges:
        if (b, a) not in present:
            if a in following:
                raise HandAssetError(f"vertex {a} starts two boundary edges: the mesh's boundary is not simple loops")
            following[a] = b
    loops = []
    while following:
        loop = [next(iter(following))]
        while (b := following.pop(loop[-1])) != loop[0]:
            if b not in following:
                raise HandAssetError(f"the boundary edges through vertex {b} do not close into a loop")
            loop.append(b)
        loops.append(loop)
    return loops


def _fan(loop: list[int], apex: int) -> np.ndarray:  # -> [n - 2, 3]
    """Triangles fanned from loop[apex], wound against the loop's direction (as the faces beside it)."""
    ring = loop[apex:] + loop[:apex]
    return np.array([(ring[0], ring[i + 1], ring[i]) for i in range(1, len(ring) - 1)], np.int64)


def wrist_cap(faces: np.ndarray, vertices: np.ndarray) -> np.ndarray:  # [F, 3], [V, 3] -> [C, 3]
    """Triangles closing every boundary loop (MANO's wrist opening): for each, the fan from the loop vertex whose
    smallest triangle is largest, so that no cap triangle is degenerate."""
    caps = []
    for loop in boundary_loops(faces):
        fans = [_fan(loop, apex) for apex in range(len(loop))]
        v = vertices[np.stack(fans)]  # [apexes, n - 2, 3, 3]
        areas = np.linalg.norm(np.cross(v[..., 1, :] - v[..., 0, :], v[..., 2, :] - v[..., 0, :]), axis=-1)
        caps.append(fans[int(areas.min(axis=1).argmax())])
    return np.concatenate(caps) if caps else np.zeros((0, 3), np.int64)


def save_npz(asset: HandAsset, path: Path) -> None:
    """Write the asset as a pickle-free .npz, atomically."""
    buf = io.BytesIO()
    np.savez(buf, name=np.array(asset.name), **asset.arrays())
    atomic.write_bytes(Path(path), buf.getvalue())


def load_npz(path: Path) -> HandAsset:
    """Read an asset written by save_npz (no pickled objects allowed)."""
    with np.load(path, allow_pickle=False) as data:
        return HandAsset(name=str(data["name"]), **{k: data[k] for k in _SHAPES})
