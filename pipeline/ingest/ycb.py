"""YCB layouts: <NNN_name>/google_16k/textured.obj and its siblings, flat folders of meshes, and simulator
folders (pybullet's visual mesh beside a collision mesh and a URDF)."""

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


# Words in a mesh file's name that mark a simulator's collision mesh (pybullet's collision_vhacd.obj, CoACD parts,
# convex hulls) or the visual mesh (pybullet's textured_simple_reoriented.obj, visual.obj).
COLLISION_WORDS = ("collision", "vhacd", "coacd", "convex", "hull")
VISUAL_WORDS = ("textured", "visual")
MAX_TEXTURE_PROBE = 2**16  # bytes of an OBJ read for its mtllib line, and the most of an MTL read for map_Kd


def _inside(path: Path, folder: Path) -> bool:
    """Whether path, its links followed, lies in folder (nothing is opened)."""
    return Path(os.path.realpath(path)).is_relative_to(os.path.realpath(folder))


def _has_texture(obj: Path) -> bool:
    """Whether the OBJ's first mtllib (in its first 64 kB) names a small regular MTL beside it with a map_Kd; an
    OBJ or MTL that is a link out of the folder is not opened."""
    if obj.suffix.lower() != ".obj" or not _inside(obj, obj.parent):
        return False
    with obj.open("rb") as f:
        head = f.read(MAX_TEXTURE_PROBE).decode("utf-8", "replace")
    names = [line.split(None, 1)[1].strip() for line in head.splitlines() if line.startswith("mtllib ")]
    mtl = obj.parent / names[0] if names else None
    if mtl is None or not mtl.is_file() or not _inside(mtl, obj.parent) or mtl.stat().st_size > MAX_TEXTURE_PROBE:
        return False
    return "map_Kd" in mtl.read_text("utf-8", "replace")


def _pick_mesh(folder: Path) -> tuple[Path | None, str]:
    """The object's mesh in folder, or None and why: a named candidate, else its one mesh file that is not a
    collision mesh, else the one of those named textured/visual, else the one with a textured material."""
    for name in CANDIDATES:
        if (folder / name).is_file():
            return folder / name, ""
    meshes = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in MESH_SUFFIXES
                    and not any(w in p.stem.lower() for w in COLLISION_WORDS))
    for prefer in (lambda p: any(w in p.stem.lower() for w in VISUAL_WORDS), _has_texture):
        if len(meshes) > 1:
            meshes = [p for p in meshes if prefer(p)] or meshes
    if len(meshes) == 1:
        return meshes[0], ""
    if not meshes:
        return None, "no textured.obj or mesh file found (collision meshes are not used)"
    return None, f"{len(meshes)} mesh files and none preferred: {', '.join(p.name for p in meshes[:4])}"


def find_ycb(root: Path) -> tuple[list[tuple[str, Path]], list[tuple[str, Path, str]]]:
    """(object_id, mesh path) for each YCB object under root (root itself when it is one object's folder), and
    (item, path, reason) for unusable folders."""
    root = Path(root)
    if not root.is_dir():
        return [], [(root.name, root, "YCB root is not a folder")]
    if any((root / name).is_file() for name in CANDIDATES) or not any(p.is_dir() for p in root.iterdir()):
        own, reason = _pick_mesh(root)
        return ([(root.name, own)], []) if own is not None else ([], [(root.name, root, reason)])
    entries, problems = [], []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        mesh, reason = _pick_mesh(folder)
        if not is_safe_id(folder.name):
            problems.append((folder.name, folder, "object id is not a safe name"))
        elif mesh is None:
            problems.append((folder.name, folder, reason))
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
