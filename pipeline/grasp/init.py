"""Approach directions and initial hand placements for grasp synthesis."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.grasp.surface import ObjectSurface

# Elevations (degrees above the table plane) of successive approach directions; azimuths advance by
# the golden angle, so any prefix of the list spreads around the object.
ELEVATIONS_DEG = (40, 10, 70, 25, 55, 5, 85, 35, 15, 60, 45, 20, 75, 30, 50, 0)
GOLDEN_DEG = 137.50776
MIN_ANTIPODAL = 0.7  # approaches whose best pinch lands on surfaces less opposed than this are skipped
APERTURE_SLACK = 1.1  # the fingers can open a little wider than the pre-shape


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def approach_direction(k: int) -> np.ndarray:
    """Unit vector [3] from the object towards the hand for the k-th attempt (never from below)."""
    elev = np.deg2rad(ELEVATIONS_DEG[k % len(ELEVATIONS_DEG)])
    azim = np.deg2rad(GOLDEN_DEG * k)
    return np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])


@dataclass(frozen=True)
class Placement:
    """An initial hand (global rotation [3, 3] and MANO translation [3], open pre-shape) and where
    its thumb and its index-middle pair should land on the surface."""

    approach: np.ndarray  # [3] from the object towards the hand
    rot: np.ndarray
    trans: np.ndarray
    thumb_goal: np.ndarray  # [3]
    fingers_goal: np.ndarray  # [3]


@dataclass(frozen=True)
class PinchFrame:
    """The open pre-shape's grasp geometry in the hand's rest frame (identity rotation, no translation)."""

    center: np.ndarray  # [3] midpoint of the thumb pad and the index-middle pads
    opposition: np.ndarray  # [3] unit, thumb pad towards the finger pads
    forward: np.ndarray  # [3] unit, out of the palm, orthogonal to opposition
    aperture: float  # metres between thumb and finger pads
    vertices: np.ndarray  # [V, 3] the pre-shape's vertices
    palm: np.ndarray  # [3] a point on the palm's skin


def pinch_frame(vertices: np.ndarray, pads: np.ndarray, palm_normal: np.ndarray, palm: np.ndarray) -> PinchFrame:
    """PinchFrame of the pre-shape (vertices [V, 3]) from its pad vertex ids (thumb first), palm normal
    and palm point."""
    fingers = 0.5 * (vertices[pads[1]] + vertices[pads[2]])
    span = fingers - vertices[pads[0]]
    opposition = _unit(span)
    forward = _unit(palm_normal - (palm_normal @ opposition) * opposition)
    return PinchFrame(center=0.5 * (vertices[pads[0]] + fingers), opposition=opposition, forward=forward,
                      aperture=float(np.linalg.norm(span)), vertices=vertices, palm=palm)


@dataclass(frozen=True)
class Pinch:
    """Where a pinch across the object lands: axis (thumb towards fingers) and the two landing points."""

    axis: np.ndarray  # [3]
    thumb: np.ndarray  # [3]
    fingers: np.ndarray  # [3]
    width: float
    antipodal: float  # -cos of the angle between the surface normals at the two landing points


def pinch_across(surface: ObjectSurface, center: np.ndarray, toward: np.ndarray, level: bool, aperture: float,
                 candidates: int = 12) -> Pinch | None:
    """Narrowest pinch through center orthogonal to the approach, with its landing points.

    level keeps the axis near horizontal, so neither thumb nor fingers go under the object.
    """
    helper = np.array([0.0, 0.0, 1.0]) if abs(toward[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = _unit(np.cross(toward, helper))
    e2 = np.cross(toward, e1)
    angles = np.linspace(0.0, np.pi, candidates, endpoint=False)
    axes = np.cos(angles)[:, None] * e1 + np.sin(angles)[:, None] * e2
    if level:
        axes = axes[np.abs(axes[:, 2]) <= 0.5]
    reach = float(np.linalg.norm(np.ptp(surface.vertices, axis=0)))
    t_a, n_a = surface.cast(center - axes * reach, axes)  # thumb side, moving along +axis
    t_b, n_b = surface.cast(center + axes * reach, -axes)
    best = None
    for i, axis in enumerate(axes):
        if not (np.isfinite(t_a[i]) and np.isfinite(t_b[i])):
            continue
        thumb, fingers = center - axis * (reach - t_a[i]), center + axis * (reach - t_b[i])
        width, antipodal = float(np.linalg.norm(fingers - thumb)), float(-n_a[i] @ n_b[i])
        score = -width
        if best is None or score > best[0]:
            best = (score, Pinch(axis=axis, thumb=thumb, fingers=fingers, width=width, antipodal=antipodal))
    return best[1] if best else None


def _through(surface: ObjectSurface, origin: np.ndarray, toward: np.ndarray) -> tuple[np.ndarray, float]:
    """First hit of a ray towards the object, and the object's thickness along it.

    A ray through the centre that misses (a ring's hole) is moved, parallel, through the surface
    point closest to its origin.
    """
    t_in = surface.ray_hit(origin, toward)
    if not np.isfinite(t_in):
        closest = surface.query(origin[None])[1][0]
        origin = closest - toward * np.linalg.norm(origin)
        t_in = surface.ray_hit(origin, toward)
        if not np.isfinite(t_in):
            return closest, 0.0
    far = origin + toward * 4 * np.linalg.norm(origin)
    t_out = surface.ray_hit(far, -toward)
    return origin + toward * t_in, float(max(0.0, np.linalg.norm(far - origin) - t_out - t_in))


def _pose_for(frame: PinchFrame, rest_wrist: np.ndarray, axis: np.ndarray, toward: np.ndarray,
              target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation [3, 3] and MANO translation [3] mapping the pinch frame onto axis and toward at target."""
    rest = np.stack([frame.opposition, frame.forward, np.cross(frame.opposition, frame.forward)], 1)
    rot = np.stack([axis, toward, np.cross(axis, toward)], 1) @ rest.T
    return rot, target - rest_wrist - rot @ (frame.center - rest_wrist)


DEPTHS = (0.01, 0.02, 0.03, 0.045, 0.06)  # candidate depths of the pinch below the first surface hit


def _best_pinch(frame: PinchFrame, rest_wrist: np.ndarray, surface: ObjectSurface, hit: np.ndarray,
                toward: np.ndarray, thickness: float, level: bool) -> tuple[np.ndarray, Pinch] | None:
    """(grasp centre, pinch) over candidate depths: most antipodal, without burying the palm."""
    best = None
    for depth in sorted({min(d, 0.5 * thickness) for d in DEPTHS}):
        center = hit + toward * depth
        pinch = pinch_across(surface, center, toward, level=level, aperture=frame.aperture)
        if pinch is None or pinch.width > APERTURE_SLACK * frame.aperture:
            continue
        rot, trans = _pose_for(frame, rest_wrist, pinch.axis, toward, center)
        palm = rot @ (frame.palm - rest_wrist) + rest_wrist + trans
        buried = min(0.0, float(surface.query(palm[None])[0][0]))
        score = pinch.antipodal + 2.0 * buried / 0.01
        if best is None or score > best[0]:
            best = (score, center, pinch)
    return None if best is None else best[1:]


def place_hand(frame: PinchFrame, rest_wrist: np.ndarray, surface: ObjectSurface, approach: np.ndarray,
               flip: bool, table_z: float, clearance: float = 0.004) -> Placement | None:
    """Hand whose pre-shape straddles the object across an antipodal pinch, seen along the approach.

    From the side, of the two mirror placements the one that keeps the hand higher is used (flip
    only varies top approaches); the hand is then raised, if needed, to clear the table. None when
    no pinch across the object fits the hand from this approach.
    """
    toward = -approach
    origin = approach * float(np.linalg.norm(np.ptp(surface.vertices, axis=0)))
    hit, thickness = _through(surface, origin, toward)
    side = abs(toward[2]) < 0.7
    found = _best_pinch(frame, rest_wrist, surface, hit, toward, thickness, level=side)
    if found is None:
        return None
    target, pinch = found
    if pinch.antipodal < MIN_ANTIPODAL:
        return None
    mirrors = [(pinch.axis, pinch.thumb, pinch.fingers), (-pinch.axis, pinch.fingers, pinch.thumb)]
    options = mirrors if side else [mirrors[int(flip)]]
    posed = [(_pose_for(frame, rest_wrist, axis, toward, target), thumb, fingers) for axis, thumb, fingers in options]

    def lowest(pose: tuple) -> float:
        rot, trans = pose
        return float(((frame.vertices - rest_wrist) @ rot.T + rest_wrist + trans)[:, 2].min())

    (rot, trans), thumb, fingers = max(posed, key=lambda p: lowest(p[0]))
    lift = np.array([0.0, 0.0, max(0.0, table_z + clearance - lowest((rot, trans)))])
    return Placement(approach=approach, rot=rot, trans=trans + lift, thumb_goal=thumb, fingers_goal=fingers)
