"""Collision parts of objects: MuJoCo treats every mesh geom as its convex hull, so a concave object is split
into convex parts with CoACD (once per object, cached as OBJ files); a nearly convex one is its own hull."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from pipeline.core import atomic

log = logging.getLogger("grasplat.sim")
CACHE_FOLDER = "collision_cache"  # in the synthesiser's report folder: its check's decompositions, for reuse


@dataclass(frozen=True)
class DecompositionSettings:
    """CoACD's concavity threshold and effort (its search lighter than its defaults: ~2 s for a mug). A closed
    mesh is not remeshed first: CoACD's voxel remeshing thickens thin walls and fills a mug's cavity."""

    convex_ratio: float = 0.95  # volume / hull volume above which the hull is used as is
    threshold: float = 0.05  # CoACD concavity threshold (its default)
    max_parts: int = 24
    mcts_iterations: int = 30
    resolution: int = 500
    seed: int = 0


@dataclass(frozen=True)
class Decomposition:
    parts: list  # [(vertices [V, 3], faces [F, 3])] convex, object frame, metres
    method: str  # hull | coacd | hull_fallback
    note: str  # why a fallback was taken; "" otherwise


def _hull(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    hull = mesh.convex_hull
    return np.asarray(hull.vertices), np.asarray(hull.faces)


def decompose(mesh: trimesh.Trimesh, s: DecompositionSettings, cache: Path | None = None,
              store: bool = True) -> Decomposition:
    """The object's convex parts: its hull when nearly convex, else CoACD's parts (the hull if CoACD fails).

    With cache, a folder, a decomposition of the same vertices, faces and settings made earlier (e.g. by the
    synthesiser's check) is read from it, and a new one is written to it when store."""
    solid = mesh.copy()
    solid.merge_vertices(merge_tex=True, merge_norm=True)
    if cache is None:
        return _decompose(solid, s)
    folder = Path(cache) / _cache_key(solid, s)
    if (folder / "decomposition.json").is_file():
        meta = json.loads((folder / "decomposition.json").read_text())
        return Decomposition(read_parts([folder / f"part_{k:02d}.obj" for k in range(meta["parts"])]),
                             meta["method"], meta["note"])
    d = _decompose(solid, s)
    if not store:
        return d
    write_parts(folder, d.parts)
    meta = {"parts": len(d.parts), "method": d.method, "note": d.note}
    atomic.write_text(folder / "decomposition.json", json.dumps(meta, sort_keys=True) + "\n")
    return d


def _cache_key(solid: trimesh.Trimesh, s: DecompositionSettings) -> str:
    h = hashlib.sha256(json.dumps(dataclasses.asdict(s), sort_keys=True).encode())
    h.update(np.ascontiguousarray(solid.vertices, np.float64).tobytes())
    h.update(np.ascontiguousarray(solid.faces, np.int64).tobytes())
    return h.hexdigest()[:24]


def _decompose(solid: trimesh.Trimesh, s: DecompositionSettings) -> Decomposition:
    if solid.is_watertight and solid.volume / solid.convex_hull.volume > s.convex_ratio:
        return Decomposition([_hull(solid)], "hull", "")
    try:
        import coacd

        coacd.set_log_level("error")
        raw = coacd.run_coacd(coacd.Mesh(np.asarray(solid.vertices), np.asarray(solid.faces)), threshold=s.threshold,
                              max_convex_hull=s.max_parts, mcts_iterations=s.mcts_iterations, mcts_max_depth=2,
                              mcts_nodes=10, resolution=s.resolution, seed=s.seed,
                              preprocess_mode="off" if solid.is_watertight else "auto")
        parts = [(np.asarray(v, np.float64), np.asarray(f, np.int64)) for v, f in raw if len(v) >= 4]
        if not parts:
            raise RuntimeError("CoACD returned no part with a volume")
    except Exception as exc:  # CoACD raises RuntimeError and others from C++; any means "use the hull"
        note = f"CoACD failed ({type(exc).__name__}: {exc}); using the convex hull"
        log.warning(note)
        return Decomposition([_hull(solid)], "hull_fallback", note)
    return Decomposition(parts, "coacd", "")


def write_parts(folder: Path, parts: list) -> list[Path]:
    """Each part as folder/part_NN.obj (atomic writes); returns the paths."""
    paths = []
    for k, (verts, faces) in enumerate(parts):
        path = folder / f"part_{k:02d}.obj"
        text = trimesh.Trimesh(verts, faces, process=False).export(file_type="obj", include_normals=False)
        atomic.write_text(path, text)
        paths.append(path)
    return paths


def read_parts(paths: list[Path]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Parts written by write_parts."""
    out = []
    for path in paths:
        mesh = trimesh.load(path, force="mesh", process=False)
        out.append((np.asarray(mesh.vertices), np.asarray(mesh.faces)))
    return out


def volume_ratio(parts: list, mesh: trimesh.Trimesh) -> float:
    """Summed volume of the parts over the mesh's (NaN for an open mesh)."""
    solid = mesh.copy()
    solid.merge_vertices(merge_tex=True, merge_norm=True)
    if not solid.is_watertight or solid.volume <= 0:
        return float("nan")
    return float(sum(trimesh.Trimesh(v, f).convex_hull.volume for v, f in parts) / solid.volume)
