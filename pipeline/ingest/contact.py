"""How the loaded hand meets its object at a grasp frame: the fingertips' distances to the surface and the deepest
penetration. They tell a grasp from a MANO sequence applied to another hand or read in the wrong convention."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pipeline.grasp.surface import ObjectSurface
from pipeline.hand import HandLayer

# A grasp's median fingertip distance past which no convention is taken as plausible: MANO's grasps of GraspXL
# touch the surface, the open hand on them sits 9-14 mm off, and the wrong convention 80-100 mm.
PLAUSIBLE_TIP_M = 0.03


@dataclass(frozen=True)
class Contact:
    """The hand against the object at one grasp frame."""

    tip_distance: np.ndarray  # [5] each fingertip's distance to the surface, thumb to pinky (m)
    max_penetration: float  # the deepest hand vertex inside the object (m)


def posed_vertices(layer: HandLayer, rot: np.ndarray, pose: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """The hand's vertices [V, 3] (object frame) for MANO global orientation [3], pose [45] in the layer's
    convention and translation [3], at zero shape."""
    def t(x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(np.asarray(x, np.float32))[None]

    with torch.no_grad():
        return layer(t(rot), t(pose), None, t(trans)).vertices[0].numpy().astype(np.float64)


def measure(vertices: np.ndarray, tips: np.ndarray, surface: ObjectSurface) -> Contact:
    """The contact of hand vertices [V, 3] with tip vertex indices [5] against the surface."""
    signed, _, _ = surface.query(vertices)
    return Contact(tip_distance=np.abs(signed[tips]).astype(np.float32), max_penetration=float(max(0.0, -signed.min())))


def pick_convention(median_tips: dict[str, float]) -> str:
    """The convention whose median fingertip distance (m) is smallest (the first named on a tie)."""
    return min(median_tips, key=lambda name: median_tips[name])
