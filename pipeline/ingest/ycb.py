"""YCB layouts: <NNN_name>/google_16k/textured.obj and its siblings, or flat folders of meshes."""

from __future__ import annotations

import os
from pathlib import Path
from xml.etree import ElementTree

from pipeline.core.ids import is_safe_id
from pipeline.core.meshes import MESH_SUFFIXES

MAX_URDF_BYTES = 2**20  # a URDF beside a mesh holds a few kB

# Preferred mesh inside one object's folder, best first.
CANDIDATES = (
    "google_16k/textured.obj", "google_64k/textured.obj", "google_512k/textured.obj", "tsdf/textured.obj",
    "poisson/textured.obj", "textured.obj", "google_16k/textured.glb", "textured.glb",
    "google_16k/nontextured.ply", "poisson/nontextured.ply", "tsdf/nontextured.ply", "nontextured.ply",
)


def _pick_mesh(folder: Path) -> Path | None:
    for name in CANDIDATES:
        if (folder / name).is_file():
            return folder / name
    meshes = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    return meshes[0] if len(meshes) == 1 else None


def find_ycb(root: Path) -> tuple[list[tuple[str, Path]], list[tuple[str, Path, str]]]:
    """(object_id, mesh path) for each YCB object under root, and (item, path, reason) for unusable folders."""
    root = Path(root)
    if not root.is_dir():
        return [], [(root.name, root, "YCB root is not a folder")]
    is_one_object = any((root / name).is_file() for name in CANDIDATES) or not any(p.is_dir() for p in root.iterdir())
    own = _pick_mesh(root) if is_one_object else None
    if own is not None:
        return [(root.name, own)], []
    entries, problems = [], []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        mesh = _pick_mesh(folder)
        if not is_safe_id(folder.name):
            problems.append((folder.name, folder, "object id is not a safe name"))
        elif mesh is None:
            problems.append((folder.name, folder, "no textured.obj or single mesh file found"))
        else:
            entries.append((folder.name, mesh))
    return entries, problems


def urdf_scale(mesh: Path) -> float | None:
    """The uniform scale a URDF beside the mesh (in its folder or the one above) gives it, as pybullet's and Isaac
    Gym's YCB models do (`<mesh filename="textured.obj" scale="0.01 0.01 0.01"/>`, the file name relative to the
    URDF); None without a usable one (URDFs that are not regular files under 1 MB, do not parse or name other
    meshes are passed over)."""
    for folder in (mesh.parent, mesh.parent.parent):
        for urdf in sorted(folder.glob("*.urdf")):
            if not urdf.is_file() or urdf.stat().st_size > MAX_URDF_BYTES:
                continue
            try:
                elements = list(ElementTree.parse(urdf).iter("mesh"))
            except (ElementTree.ParseError, OSError):
                continue
            for element in elements:
                named = os.path.normpath(urdf.parent / element.get("filename", ""))
                if named == os.path.normpath(mesh) and (scale := _uniform(element.get("scale"))):
                    return scale
    return None


def _uniform(text: str | None) -> float | None:
    """The one positive value of a URDF scale attribute ("s s s" or "s"), else None."""
    try:
        values = {float(v) for v in (text or "").split()}
    except ValueError:
        return None
    return next(iter(values)) if len(values) == 1 and 0 < next(iter(values)) < float("inf") else None
