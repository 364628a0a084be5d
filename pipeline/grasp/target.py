"""An object to grasp: its closed surface for the optimiser and its textured mesh for the contact sheet."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from pipeline.core import meshes
from pipeline.grasp.surface import ObjectSurface


@dataclass(frozen=True)
class GraspObject:
    """An object to grasp: its closed surface and what its contact sheet needs."""

    object_id: str
    surface: ObjectSurface
    mesh: trimesh.Trimesh  # as loaded, with texture visuals when present
    color: np.ndarray  # [3]


def load_grasp_object(object_id: str, path: Path) -> GraspObject:
    """Load and check a mesh (metres, centred); raises MeshError with the reason."""
    info = meshes.load_mesh(path, object_id)
    return GraspObject(object_id, ObjectSurface(info.closed.vertices, info.closed.faces), info.mesh, info.base_color)
