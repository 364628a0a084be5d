"""The embedded default object set, laid out like the GraspXL release."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pipeline import atomic
from pipeline.objects.export import write_textured_obj
from pipeline.objects.families import FAMILIES
from pipeline.objects.surfaces import UVMesh
from pipeline.objects.textures import PATTERNS, texture


def object_ids(count: int, families: tuple[str, ...] = tuple(FAMILIES)) -> list[str]:
    """Ids of the generated objects: the family name and a running number, families in turn."""
    return [f"{families[i % len(families)]}_{i:03d}" for i in range(count)]


def generate_object(object_id: str, seed: int, texture_size: int) -> tuple[UVMesh, np.ndarray]:
    """Mesh (centred on its bounding box, z up) and texture of one object, determined by id and seed."""
    family, index = object_id.rsplit("_", 1)
    rng = np.random.default_rng([seed, int(index)])
    mesh = FAMILIES[family](rng)
    center = (mesh.vertices.max(axis=0) + mesh.vertices.min(axis=0)) / 2
    image = texture(PATTERNS[rng.integers(len(PATTERNS))], rng, texture_size)
    return UVMesh(mesh.vertices - center, mesh.faces, mesh.uv), image


MARKER = "grasplat_embedded.json"


def write_catalog(root: Path, count: int, seed: int, texture_size: int = 256, size_class: str = "large") -> list[Path]:
    """Write count objects under root/object_dataset/<size_class>/<id>/ (replacing an earlier catalog there)."""
    root = Path(root)
    if (root / MARKER).is_file():
        shutil.rmtree(root / "object_dataset", ignore_errors=True)
    elif (root / "object_dataset").exists():
        raise FileExistsError(f"{root} holds an object_dataset that grasplat did not generate; choose another folder")
    paths = []
    for object_id in tqdm(object_ids(count), desc="objects", unit="obj"):
        mesh, image = generate_object(object_id, seed, texture_size)
        paths.append(write_textured_obj(root / "object_dataset" / size_class / object_id, object_id, mesh, image))
    atomic.write_text(root / MARKER, json.dumps({"generator": "grasplat synthesize", "num_objects": count,
                                                 "seed": seed, "texture_size": texture_size}, sort_keys=True) + "\n")
    return paths
