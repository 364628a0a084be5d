"""Writing textured meshes as OBJ + MTL + PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.core import atomic
from pipeline.objects.surfaces import UVMesh


def obj_text(mesh: UVMesh, name: str, textured: bool = True) -> str:
    """Wavefront OBJ; textured: one material and a UV per vertex (indices shared between v and vt)."""
    lines = [f"# grasplat object {name}"] + ([f"mtllib {name}.mtl"] if textured else []) + [f"o {name}"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices]
    if textured:
        lines += [f"vt {u:.6f} {v:.6f}" for u, v in mesh.uv]
        lines.append("usemtl material_0")
        lines += [f"f {a}/{a} {b}/{b} {c}/{c}" for a, b, c in mesh.faces + 1]
    else:
        lines += [f"f {a} {b} {c}" for a, b, c in mesh.faces + 1]
    return "\n".join(lines) + "\n"


def mtl_text(texture_name: str) -> str:
    """A white diffuse material so the texture is shown unmodulated."""
    return ("newmtl material_0\nKa 1.000000 1.000000 1.000000\nKd 1.000000 1.000000 1.000000\n"
            f"Ks 0.000000 0.000000 0.000000\nd 1.000000\nillum 1\nmap_Kd {texture_name}\n")


def write_textured_obj(folder: Path, name: str, mesh: UVMesh, image: np.ndarray | None) -> Path:
    """Write <name>.obj, and with an image <name>.mtl and <name>.png, into folder; returns the OBJ path."""
    if image is not None:
        atomic.write_png(folder / f"{name}.png", image)
        atomic.write_text(folder / f"{name}.mtl", mtl_text(f"{name}.png"))
    atomic.write_text(folder / f"{name}.obj", obj_text(mesh, name, textured=image is not None))
    return folder / f"{name}.obj"
