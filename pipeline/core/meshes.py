"""Loading textured meshes (OBJ + MTL + PNG, GLB, PLY) with trimesh, and checking them."""

from __future__ import annotations

import colorsys
import hashlib
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

from pipeline.core import ids

MESH_SUFFIXES = (".obj", ".glb", ".gltf", ".ply", ".stl", ".off")
MAX_TEXTURE_PIXELS = 8192 * 8192  # larger images are refused as decompression bombs


class MeshError(ValueError):
    """A mesh file that cannot be used, with the reason."""


@dataclass(frozen=True)
class MeshInfo:
    """What ingest records about one mesh file (vertices in file units)."""

    vertices: np.ndarray  # [V, 3]
    faces: np.ndarray  # [F, 3]
    texture_path: Path | None
    textured: bool
    base_color: np.ndarray  # [3] sRGB in [0, 1]
    watertight: bool
    sha256: str
    mesh: trimesh.Trimesh  # as loaded, with its visuals (texture or colours)
    closed: trimesh.Trimesh  # vertices at equal positions merged across UV seams: the closed surface


def fallback_color(object_id: str) -> np.ndarray:
    """Documented appearance of untextured meshes: a muted colour whose hue comes from the id's hash."""
    hue = (ids.stable_hash(object_id) >> 32) / 0xFFFFFFFF
    return np.array(colorsys.hsv_to_rgb(hue, 0.35, 0.8))


def _mtl_textures(obj_path: Path) -> list[Path]:
    """Diffuse texture files named by the OBJ's material libraries; raises MeshError if one is missing."""
    text = obj_path.read_text(errors="replace")
    textures = []
    for lib in re.findall(r"^\s*mtllib\s+(.+?)\s*$", text, flags=re.M):
        mtl = obj_path.parent / lib
        if not mtl.is_file():
            raise MeshError(f"material library '{lib}' is missing")
        for tex in re.findall(r"^\s*map_Kd\s+(?:-\S+\s+\S+\s+)*(.+?)\s*$", mtl.read_text(errors="replace"), flags=re.M):
            path = mtl.parent / tex.replace("\\", "/")
            if not path.is_file():
                raise MeshError(f"texture '{tex}' named in {mtl.name} is missing")
            textures.append(path)
    return textures


def texture_mean(path: Path) -> np.ndarray:
    """Mean colour [3] of an image, refusing undecodable files and decompression bombs."""
    try:
        with Image.open(path) as img:
            if img.width * img.height > MAX_TEXTURE_PIXELS:
                raise MeshError(f"texture {path.name} is {img.width}x{img.height}, over the pixel limit")
            img.draft("RGB", (256, 256))
            small = img.convert("RGB").resize((64, 64))
    except (OSError, Image.DecompressionBombError, SyntaxError) as exc:
        raise MeshError(f"texture {path.name} cannot be decoded: {exc}") from None
    return np.asarray(small, dtype=np.float64).reshape(-1, 3).mean(axis=0) / 255.0


def _as_mesh(path: Path) -> trimesh.Trimesh:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for broken files
        raise MeshError(f"unreadable mesh: {type(exc).__name__}: {exc}".splitlines()[0]) from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError("file holds no triangle mesh")
    return loaded


def _check_geometry(vertices: np.ndarray, faces: np.ndarray) -> None:
    if len(faces) == 0 or len(vertices) < 3:
        raise MeshError("mesh has no faces (empty file, or nothing in it could be read)")
    if not np.isfinite(vertices).all():
        raise MeshError("mesh has NaN or infinite vertex coordinates")
    if np.ptp(vertices, axis=0).min() <= 0:
        raise MeshError("mesh is degenerate (zero extent along an axis)")


def uv_texture(mesh: trimesh.Trimesh) -> tuple[np.ndarray, Image.Image] | None:
    """(UV per vertex [V, 2], texture image) of a loaded mesh, simple or PBR material; None if untextured."""
    uv = getattr(mesh.visual, "uv", None)
    material = getattr(mesh.visual, "material", None)
    image = getattr(material, "image", None) or getattr(material, "baseColorTexture", None)
    if uv is None or image is None or len(uv) != len(mesh.vertices):
        return None
    return np.asarray(uv, np.float64), image


def _appearance(mesh: trimesh.Trimesh, textures: list[Path], texture_colors: list[np.ndarray],
                object_id: str) -> tuple[bool, np.ndarray]:
    """(textured, base colour [3]) from an MTL texture, an embedded texture, vertex colours or the fallback."""
    uv = getattr(mesh.visual, "uv", None)
    if textures:
        if uv is None or len(uv) != len(mesh.vertices):
            raise MeshError(f"texture {textures[0].name} is given but the mesh has no UV coordinates")
        return True, texture_colors[0]
    embedded = uv_texture(mesh)
    if embedded is not None:
        return True, np.asarray(embedded[1].convert("RGB").resize((64, 64)), np.float64).reshape(-1, 3).mean(0) / 255
    if mesh.visual.kind == "vertex":
        return False, np.asarray(mesh.visual.vertex_colors, np.float64)[:, :3].mean(axis=0) / 255
    return False, fallback_color(object_id)


def load_mesh(path: Path, object_id: str) -> MeshInfo:
    """Load and check one mesh file; raises MeshError naming the problem."""
    path = Path(path)
    textures = _mtl_textures(path) if path.suffix.lower() == ".obj" else []
    colors = [texture_mean(t) for t in textures]  # undecodable images are named before trimesh drops them
    mesh = _as_mesh(path)
    vertices, faces = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    _check_geometry(vertices, faces)
    textured, color = _appearance(mesh, textures, colors, object_id)
    merged = trimesh.Trimesh(vertices, faces, process=False)
    merged.merge_vertices(merge_tex=True, merge_norm=True)
    return MeshInfo(vertices=vertices, faces=faces, texture_path=textures[0] if textures else None,
                    textured=textured, base_color=color, watertight=bool(merged.is_watertight),
                    sha256=hashlib.sha256(path.read_bytes()).hexdigest(), mesh=mesh, closed=merged)


def detect_scale(extents: list[float], units: str) -> float:
    """Factor from file units to metres for a collection: given ('m', 'cm', 'mm') or guessed.

    The guess uses the median largest extent of the collection's objects, since hand-sized objects
    (5-30 cm) read 0.05-0.3 in metres, 5-30 in centimetres and 50-300 in millimetres.
    """
    factors = {"m": 1.0, "cm": 0.01, "mm": 0.001}
    if units != "auto":
        if units not in factors:
            raise ValueError(f"units must be auto, m, cm or mm, not {units!r}")
        return factors[units]
    typical = float(np.median(extents)) if len(extents) else 0.0
    if typical <= 1.5:
        return 1.0
    return 0.01 if typical <= 40 else 0.001


def load_object_mesh(obj: dict, base: Path) -> trimesh.Trimesh:
    """An objects-table row's mesh with its visuals, in metres in the object's frame (scale, then offset)."""
    mesh = load_mesh(base / obj["mesh_path"], obj["object_id"]).mesh.copy()
    mesh.apply_scale(obj["scale_to_m"])
    mesh.apply_translation(-np.asarray(obj["center_offset"]))
    return mesh
