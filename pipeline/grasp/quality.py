"""Geometric grasp quality: contacts, penetration, pad distances, opposition, and a pass/fail."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.grasp.handparts import DIGITS, HandParts
from pipeline.grasp.surface import ObjectSurface

CONTACT_M = 0.003  # a digit touches when one of its vertices is within 3 mm of the surface
MAX_PENETRATION_M = 0.002
TABLE_TOLERANCE_M = 0.001
FRICTION = 1.0  # skin on common materials; GraspXL simulated with 3.0
MIN_OPPOSITION = float(np.cos(np.arctan(FRICTION)))


@dataclass(frozen=True)
class GraspQuality:
    """Measured quality of one grasp (metres); passed follows the documented criteria."""

    touching: tuple  # five bools, DIGITS order
    pad_distance: np.ndarray  # [5] signed distance of each pad to the surface
    max_penetration: float
    opposition: float  # best pair of thumb and finger: cos of the larger angle between a contact's inward
    # normal and the line joining the two contacts (two-contact force closure when >= MIN_OPPOSITION)
    below_table: float
    passed: bool
    reason: str

    @property
    def contact_count(self) -> int:
        return int(sum(self.touching))

    @property
    def contacts(self) -> str:
        """The touching digits, thumb to pinky, as 'TIMRP' with '.' for a digit not in contact."""
        return "".join(name[0].upper() if on else "." for name, on in zip(DIGITS, self.touching, strict=True))


def assess(vertices: np.ndarray, parts: HandParts, surface: ObjectSurface, table_z: float) -> GraspQuality:
    """Quality of a posed hand (vertices [778, 3], object frame) on surface."""
    dist, closest, normal = surface.query(vertices)
    nearest = [digit[np.argmin(dist[digit])] for digit in parts.digit_vertices]
    touching = [bool(dist[i] <= CONTACT_M) for i in nearest]
    opposition = max((antipodal_cos(closest[nearest[0]], normal[nearest[0]], closest[i], normal[i])
                      for i, t in zip(nearest[1:], touching[1:], strict=True) if t), default=-1.0)
    penetration = float(max(0.0, -dist.min()))
    below = float(max(0.0, table_z - vertices[:, 2].min()))
    problems = []
    if not touching[0]:
        problems.append("thumb not in contact")
    if sum(touching[1:]) < 2:
        problems.append(f"only {sum(touching[1:])} finger(s) besides the thumb in contact")
    if penetration > MAX_PENETRATION_M:
        problems.append(f"penetration {penetration * 1000:.1f} mm")
    if opposition < MIN_OPPOSITION:
        problems.append("no finger opposes the thumb within the friction cone")
    if below > TABLE_TOLERANCE_M:
        problems.append(f"hand {below * 1000:.1f} mm below the table")
    return GraspQuality(touching=tuple(touching), pad_distance=dist[parts.pads], max_penetration=penetration,
                        opposition=opposition, below_table=below, passed=not problems,
                        reason="; ".join(problems) or "ok")


def antipodal_cos(p: np.ndarray, n_p: np.ndarray, q: np.ndarray, n_q: np.ndarray) -> float:
    """Cosine of the larger angle between each contact's inward normal and the line to the other contact.

    Two frictional contacts hold an object against any force (Nguyen's test) when this is at least
    cos(arctan(friction)): the joining line lies inside both friction cones.
    """
    line = q - p
    length = float(np.linalg.norm(line))
    if length < 1e-9:
        return -1.0
    line /= length
    return float(min(-n_p @ line, n_q @ line))


def describe(q: GraspQuality) -> str:
    """One line: which digits touch, penetration and the verdict."""
    return f"contacts {q.contacts} pen {q.max_penetration * 1000:.2f} mm: {q.reason}"
