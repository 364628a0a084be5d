"""Builders for GraspXL- and YCB-layout folders, good and broken, written by the tests."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from pipeline.core.atomic import png_bytes
from pipeline.objects.catalog import generate_object
from pipeline.objects.export import write_textured_obj
from pipeline.objects.surfaces import UVMesh


class Exploit:
    def __reduce__(self):
        return (os.system, ("echo pwned",))


def sequence_dict(object_id: str, frames: int = 30, lift_at: int | None = 20, seed: int = 0) -> dict:
    """A GraspXL-format sequence: the object rests, then rises 1 mm per frame from lift_at."""
    rng = np.random.default_rng(seed)
    z = np.full(frames, 0.55, np.float32)
    if lift_at is not None:
        z[lift_at:] += 0.001 * np.arange(1, frames - lift_at + 1)
    obj_trans = np.stack([np.full(frames, 1.0), np.zeros(frames), z], 1).astype(np.float32)
    return {
        "right_hand": {"trans": (obj_trans + [0.0, -0.1, 0.05]).astype(np.float32),
                       "rot": rng.normal(0, 0.5, (frames, 3)).astype(np.float32),
                       "pose": rng.normal(0, 0.2, (frames, 45)).astype(np.float32)},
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

# (kind, item, reason fragment) expected in the rejects table for each broken input.
BROKEN_EXPECTED = [
    ("object", "garbage_mesh", "no faces"),
    ("object", "garbage_glb", "unreadable mesh"),
    ("object", "empty_mesh", "no faces"),
    ("object", "nan_mesh", "NaN"),
    ("object", "missing_texture", "missing"),
    ("object", "bad_texture", "cannot be decoded"),
    ("object", "texture_without_uv", "no UV"),
    ("object", "bad id!", "safe name"),
    ("sequence", "good_a/mano_dataset_1/2", "NaN"),
    ("sequence", "good_a/mano_dataset_1/3", "shape"),
    ("sequence", "good_a/mano_dataset_1/4", "missing object key"),
    ("sequence", "good_a/mano_dataset_1/5", "unsafe pickle"),
    ("sequence", "good_a/mano_dataset_1/6", "unreadable .npy"),
    ("sequence", "good_a/mano_dataset_1/7", "frame count"),
    ("sequence", "good_a/mano_dataset_1/8", "expected a dict"),
    ("sequence", "good_a/mano_dataset_1/9", "missing hand key"),
    ("sequence", "ghost/mano_dataset_1/1", "no ingested object"),
    ("sequence", "garbage_mesh/mano_dataset_1/1", "no ingested object"),
    ("grasp", "good_b/mano_dataset_1/1", "never rises"),
]


def write_broken_corpus(root: Path) -> None:
    """Two good objects with good sequences, plus one broken input of each kind in BROKEN_EXPECTED."""
    for object_id in ("good_a", "good_b"):
        add_object(root, object_id)
    save_sequence(root, "good_a", 1, sequence_dict("good_a"))
    save_sequence(root, "good_b", 1, sequence_dict("good_b", lift_at=None))
    _raw_object(root, "garbage_mesh", "\x00\x01 this is not a mesh \xff" * 20)
    glb = Path(root) / "object_dataset" / "large" / "garbage_glb" / "garbage_glb.glb"
    glb.parent.mkdir(parents=True)
    glb.write_bytes(b"glTF\x02\x00\x00\x00" + bytes(range(256)))
    _raw_object(root, "empty_mesh", "# nothing here\nv 0 0 0\n")
    _raw_object(root, "nan_mesh", TRIANGLE.replace("v 0.1 0 0", "v nan 0 0"))
    _raw_object(root, "missing_texture", "mtllib missing_texture.mtl\n" + TRIANGLE, MTL.format("missing_texture"))
    _raw_object(root, "bad_texture", "mtllib bad_texture.mtl\n" + TRIANGLE, MTL.format("bad_texture"), b"PNG?no")
    _raw_object(root, "texture_without_uv", "mtllib texture_without_uv.mtl\n" + TRIANGLE,
                MTL.format("texture_without_uv"), png_bytes(np.zeros((4, 4, 3), np.uint8)))
    add_object(root, "bad id!")
    good = sequence_dict("good_a")
    nan = sequence_dict("good_a")
    nan["right_hand"]["pose"][3, 7] = np.nan
    save_sequence(root, "good_a", 2, nan)
    short = sequence_dict("good_a")
    short["right_hand"]["pose"] = short["right_hand"]["pose"][:, :44]
    save_sequence(root, "good_a", 3, short)
    save_sequence(root, "good_a", 4, {"right_hand": good["right_hand"], "other": good["good_a"]})
    save_sequence(root, "good_a", 5, {"right_hand": good["right_hand"], "good_a": Exploit()})
    path = save_sequence(root, "good_a", 6, good)
    path.write_bytes(path.read_bytes()[:300])
    mismatch = sequence_dict("good_a")
    mismatch["good_a"]["trans"] = mismatch["good_a"]["trans"][:-3]
    save_sequence(root, "good_a", 7, mismatch)
    np.save(Path(root) / "mano_dataset_1/large/good_a/mano_8.npy", np.zeros((5, 3)))
    save_sequence(root, "good_a", 9, {"good_a": good["good_a"]})
    save_sequence(root, "ghost", 1, sequence_dict("ghost"))
    save_sequence(root, "garbage_mesh", 1, sequence_dict("garbage_mesh"))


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
