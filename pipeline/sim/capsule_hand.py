"""The MANO-capsule hand: one capsule per bone of the posed hand layer's skeleton, fitted to the posed mesh's
flesh around that bone, and a flexion hinge at every finger joint, so a grasp is simulated in its own pose."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# joints21 indices of each finger's three joints and its tip (MANO's skeleton order, tips from 16 on)
FINGERS = {"thumb": (13, 14, 15, 16), "index": (1, 2, 3, 17), "middle": (4, 5, 6, 18), "ring": (10, 11, 12, 19),
           "pinky": (7, 8, 9, 20)}
PALM_BONES = ((0, 1), (0, 4), (0, 10), (0, 7), (1, 7), (0, 13))  # wrist to the knuckles, across them, the thumb
MIN_RADIUS, MAX_RADIUS = 0.004, 0.02


@dataclass(frozen=True)
class Bone:
    """A capsule from start to end [3] (object frame, metres) on a finger ("palm" for the palm)."""

    finger: str
    start: np.ndarray
    end: np.ndarray
    radius: float


@dataclass(frozen=True)
class Hinge:
    """A flexion joint of a finger at pos [3] about axis [3]; positive angles close the finger."""

    finger: str
    index: int  # 0 knuckle, 1 middle, 2 distal
    pos: np.ndarray
    axis: np.ndarray


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:  # [N, 3] -> [N]
    ab = b - a
    t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-12), 0, 1)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def fit_capsule(points: np.ndarray, start: np.ndarray, end: np.ndarray, finger: str,
                quantile: float = 0.35) -> Bone:
    """The capsule along start -> end [3], moved across to the centre of the bone's flesh points [N, 3], with
    the radius reaching a quantile of them (below the median, so it stays inside the skin)."""
    if len(points) == 0:
        return Bone(finger, start, end, MIN_RADIUS)
    axis = (end - start) / max(np.linalg.norm(end - start), 1e-9)
    rel = points - start
    across = rel - np.outer(rel @ axis, axis)
    shift = across.mean(0)
    d = _segment_distance(points, start + shift, end + shift)
    return Bone(finger, start + shift, end + shift, float(np.clip(np.quantile(d, quantile), MIN_RADIUS, MAX_RADIUS)))


def _inset(bone: Bone, start: float, end: float) -> Bone:
    """The bone with its ends pulled in by start and end times its radius: caps stop short of the joint
    centres, where a flexed finger's skin folds in, and a tip's cap ends at the tip (a skin vertex)."""
    length = np.linalg.norm(bone.end - bone.start)
    axis = (bone.end - bone.start) / max(length, 1e-9)
    pull = min(1.0, 0.45 * length / max((start + end) * bone.radius, 1e-9))  # never shorter than 10%
    return Bone(bone.finger, bone.start + pull * start * bone.radius * axis, bone.end - pull * end * bone.radius * axis,
                bone.radius)


def palm_normal(joints21: np.ndarray, side: float) -> np.ndarray:
    """Unit normal of the palm towards where the fingers close (side: +1 or -1, the hand's handedness)."""
    across = joints21[1] - joints21[7]  # pinky knuckle to index knuckle
    n = np.cross(across, joints21[4] - joints21[0])
    return side * n / np.linalg.norm(n)


def palm_side(curled_joints21: np.ndarray) -> float:
    """The sign that makes palm_normal point to the fingertips of a curled hand."""
    n = palm_normal(curled_joints21, 1.0)
    knuckles = curled_joints21[[1, 4, 7, 10]].mean(0)
    tips = curled_joints21[[17, 18, 19, 20]].mean(0)
    return 1.0 if (tips - knuckles) @ n > 0 else -1.0


def flexion_axis(parent: np.ndarray, child: np.ndarray, towards: np.ndarray) -> np.ndarray:
    """Unit axis about which positive rotation bends the child bone [3] further towards the direction towards
    [3] (the palm normal for a finger): the normal of the plane of a bent joint, or child x towards for a
    straight one."""
    p, c = parent / np.linalg.norm(parent), child / np.linalg.norm(child)
    axis = np.cross(p, c)
    if np.linalg.norm(axis) < np.sin(np.deg2rad(15)):
        axis = np.cross(c, towards)
    axis = axis / np.linalg.norm(axis)
    return axis if np.cross(axis, c) @ towards >= 0 else -axis


def closing_direction(joints21: np.ndarray, finger: str, joint: int, normal: np.ndarray) -> np.ndarray:
    """Where a finger joint's bone closes to: the palm normal for a finger; for the thumb, the point 3 cm off
    the palm above the pinky's knuckle (opposition across the palm)."""
    if finger != "thumb":
        return normal
    target = joints21[7] + 0.03 * normal - joints21[joint]
    return target / np.linalg.norm(target)


def capsule_hand(joints21: np.ndarray, vertices: np.ndarray, owner: np.ndarray, side: float) -> tuple[list, list]:
    """Bones and hinges of the hand posed at joints21 [21, 3] with mesh vertices [778, 3]; owner [778] is each
    vertex's main skinning joint (the hand asset's weights.argmax(1))."""
    normal = palm_normal(joints21, side)
    palm = vertices[owner == 0]
    bones = [fit_capsule(palm, joints21[s], joints21[e], "palm") for s, e in PALM_BONES]
    hinges = []
    for finger, chain in FINGERS.items():
        for k in range(3):
            start, end = chain[k], chain[k + 1]
            parent_start = 0 if k == 0 else chain[k - 1]
            bones.append(_inset(fit_capsule(vertices[owner == start], joints21[start], joints21[end], finger),
                                0.5, 1.0 if k == 2 else 0.5))
            axis = flexion_axis(joints21[start] - joints21[parent_start], joints21[end] - joints21[start],
                                closing_direction(joints21, finger, start, normal))
            hinges.append(Hinge(finger, k, joints21[start], axis))
    return bones, hinges
