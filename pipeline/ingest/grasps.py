"""The grasp frame of a sequence: the hand has closed, and the object has risen from where it stood then."""

from __future__ import annotations

import numpy as np

CLOSED_SHARE = 0.9  # the fingers have closed once their flexion has covered this share of its rise to its peak


def finger_flexion(hand_pose: np.ndarray) -> np.ndarray:  # [T, 45] absolute axis-angle -> [T]
    """Each frame's summed rotation angle (rad) of the 15 finger joints: how far the fingers have closed."""
    return np.linalg.norm(np.asarray(hand_pose, np.float64).reshape(len(hand_pose), 15, 3), axis=2).sum(axis=1)


def closed_frame(hand_pose: np.ndarray) -> int:  # [T, 45] absolute axis-angle
    """First frame whose finger flexion has covered CLOSED_SHARE of its rise from frame 0 to its peak."""
    flex = finger_flexion(hand_pose)
    return int(np.flatnonzero(flex >= flex[0] + CLOSED_SHARE * (flex.max() - flex[0]))[0])


def grasp_frame(object_trans: np.ndarray, hand_pose: np.ndarray, threshold: float) -> int | None:
    """First frame, from the one the fingers have closed in, whose object height exceeds the height at that
    closing frame by threshold metres (object_trans [T, 3], hand_pose [T, 45] absolute); None if it never does.

    Real GraspXL sequences let the object settle, then nudge it with the approaching hand before the lift: a rise
    measured from frame 0 fires there, with the fingers still open."""
    start = closed_frame(hand_pose)
    rise = object_trans[start:, 2] - object_trans[start, 2]
    hits = np.flatnonzero(rise >= threshold)
    return start + int(hits[0]) if len(hits) else None
