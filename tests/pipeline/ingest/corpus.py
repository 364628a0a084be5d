"""Builders for GraspXL- and YCB-layout folders, good and broken, written by the tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.core import atomic
from pipeline.objects.catalog import generate_object
from pipeline.objects.export import mtl_text, obj_text, write_textured_obj
from pipeline.objects.surfaces import UVMesh


def sequence_dict(object_id: str, frames: int = 30, lift_at: int | None = 20, seed: int = 0) -> dict:
    """A GraspXL-format sequence: the fingers close over the first 10 frames, the object rests, then rises 1 mm per
    frame from lift_at."""
    rng = np.random.default_rng(seed)
    closing = np.clip(np.arange(frames) / 10, 0, 1)[:, None]
    z = np.full(frames, 0.55, np.float32)
    if lift_at is not None:
        z[lift_at:] += 0.001 * np.arange(1, frames - lift_at + 1)
    obj_trans = np.stack([np.full(frames, 1.0), np.zeros(frames), z], 1).astype(np.float32)
    return {
        "right_hand": {"trans": (obj_trans + [0.0, -0.1, 0.05]).astype(np.float32),
                       "rot": rng.normal(0, 0.5, (frames, 3)).astype(np.float32),
                       "pose": (closing * rng.normal(0, 0.2, 45)).astype(np.float32)},
        object_id: {"trans": obj_trans, "rot": rng.normal(0, 0.1, (frames, 3)).astype(np.float32),
                    "angle": np.zeros((frames, 1), np.float32)},
    }


def save_sequence(root: Path, object_id: str, k: int, data, dataset: str = "mano_dataset_1") -> Path:
    path = Path(root) / dataset / "large" / object_id / f"mano_{k}.npy"
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path, np.array(data, dtype=object), allow_pickle=True)
    return path


def add_object(root: Path, object_id: str, template: str = "box_000", seed: int = 0) -> Path:
    mesh, image = generate_object(template, seed, 16)
    return write_textured_obj(Path(root) / "object_dataset" / "large" / object_id, object_id, mesh, image)


def _raw_object(root: Path, object_id: str, obj: str, mtl: str | None = None, png: bytes | None = None) -> None:
    folder = Path(root) / "object_dataset" / "large" / object_id
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{object_id}.obj").write_text(obj)
    if mtl is not None:
        (folder / f"{object_id}.mtl").write_text(mtl)
    if png is not None:
        (folder / f"{object_id}.png").write_bytes(png)


TRIANGLE = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"
MTL = "newmtl m\nKd 1 1 1\nmap_Kd {}.png\n"

def write_ycb(root: Path, units_scale: float = 100.0) -> dict[str, Path]:
    """A YCB-layout folder: two google_16k objects and one flat object, in the given units, off-centre."""
    made = {}
    for name, template, layout in (("003_cracker_box", "box_000", "google_16k"), ("005_tomato_soup_can",
                                   "cylinder_001", "google_16k"), ("flat_mug", "mug_003", "")):
        mesh, image = generate_object(template, 0, 16)
        folder = Path(root) / name / layout if layout else Path(root) / name
        shifted = UVMesh((mesh.vertices + [0.02, -0.03, 0.05]) * units_scale, mesh.faces, mesh.uv)
        made[name] = write_textured_obj(folder, "textured", shifted, image)
    return made


def true_extents(template: str) -> np.ndarray:
    """The extents (m) of the generated object that write_ycb and the layout builders below write."""
    return np.ptp(generate_object(template, 0, 16)[0].vertices, axis=0)


PYBULLET_URDF = ('<robot name="{name}"><link name="base"><visual><geometry>'
                 '<mesh filename="{mesh}" scale="{s} {s} {s}"/></geometry></visual><collision><geometry>'
                 '<mesh filename="collision_vhacd.obj" scale="{s} {s} {s}"/></geometry></collision></link></robot>')


def write_pybullet_ycb(folder: Path, template: str, units_scale: float, urdf_scale: float) -> Path:
    """pybullet-object-models' layout: textured_simple_reoriented.obj (+ .mtl, texture_map.png) beside
    collision_vhacd.obj (an untextured hull) and model.urdf naming both with urdf_scale."""
    mesh, image = generate_object(template, 0, 16)
    scaled = UVMesh(mesh.vertices * units_scale, mesh.faces, mesh.uv)
    name = "textured_simple_reoriented"
    atomic.write_png(folder / "texture_map.png", image)
    atomic.write_text(folder / f"{name}.mtl", mtl_text("texture_map.png"))
    atomic.write_text(folder / f"{name}.obj", obj_text(scaled, name))
    hull = UVMesh(scaled.vertices[:4] * 1.3, np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]]), None)
    atomic.write_text(folder / "collision_vhacd.obj", obj_text(hull, "collision_vhacd", textured=False))
    atomic.write_text(folder / "model.urdf", PYBULLET_URDF.format(name=folder.name, mesh=f"{name}.obj", s=urdf_scale))
    return folder / f"{name}.obj"


def write_flat_mi_ycb(folder: Path, template: str, units_scale: float) -> Path:
    """The flat layout of YCB_sim-style sets: textured.obj + textured.mtl naming MI_<name>_D.png, no subfolder."""
    mesh, image = generate_object(template, 0, 16)
    texture = f"MI_{folder.name}_D.png"
    atomic.write_png(folder / texture, image)
    atomic.write_text(folder / "textured.mtl", mtl_text(texture))
    atomic.write_text(folder / "textured.obj", obj_text(UVMesh(mesh.vertices * units_scale, mesh.faces, mesh.uv),
                                                        "textured"))
    return folder / "textured.obj"
