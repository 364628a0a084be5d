"""Bring a user's meshes (YCB layout, a GraspXL object folder, or a flat folder) into the GraspXL layout."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.core import meshes
from pipeline.core.rejects import Rejects, display_path
from pipeline.ingest import graspxl, ycb
from pipeline.objects.export import write_textured_obj
from pipeline.objects.surfaces import UVMesh


def _find(root: Path) -> tuple[list[tuple[str, Path]], list]:
    if (Path(root) / "object_dataset").is_dir():
        entries, problems = graspxl.find_objects(root)
        return [(e.object_id, e.mesh_path) for e in entries], problems
    return ycb.find_ycb(root)


def import_meshes(mesh_root: Path, units: str, out_root: Path, base: Path, rejects: Rejects,
                  size_class: str = "large") -> list[Path]:
    """Write every usable mesh under mesh_root, in metres and centred, as out_root/object_dataset/<size>/<id>/."""
    entries, problems = _find(mesh_root)
    for item, path, reason in problems:
        rejects.add("object", item, display_path(path, base), reason)
    loaded = []
    for object_id, path in entries:
        try:
            info = meshes.load_mesh(path, object_id)
        except meshes.MeshError as exc:
            rejects.add("object", object_id, display_path(path, base), str(exc))
            continue
        loaded.append((object_id, info))
    scale = meshes.detect_scale([float(np.ptp(i.vertices, axis=0).max()) for _, i in loaded], units)
    written = []
    for object_id, info in loaded:
        verts = info.vertices * scale
        verts -= (verts.max(axis=0) + verts.min(axis=0)) / 2
        found = meshes.uv_texture(info.mesh)
        uv, image = (found[0], np.asarray(found[1].convert("RGB"))) if found else (np.zeros((len(verts), 2)), None)
        written.append(write_textured_obj(Path(out_root) / "object_dataset" / size_class / object_id, object_id,
                                          UVMesh(verts, info.faces, uv), image))
    return written
