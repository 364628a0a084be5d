"""YCB layouts: <NNN_name>/google_16k/textured.obj and its siblings, or flat folders of meshes."""

from __future__ import annotations

from pathlib import Path

from pipeline.core.ids import is_safe_id
from pipeline.core.meshes import MESH_SUFFIXES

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
