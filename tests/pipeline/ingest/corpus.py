"""Builders for GraspXL- and YCB-layout folders, good and broken, written by the tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.objects.catalog import generate_object
from pipeline.objects.export import write_textured_obj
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
