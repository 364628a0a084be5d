"""The grasp frame of a sequence and the hand expressed in the object's frame."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def grasp_frame(object_trans: np.ndarray, threshold: float) -> int | None:
    """First frame whose object height exceeds the start height by threshold metres, or None."""
    rise = object_trans[:, 2] - object_trans[0, 2]
    hits = np.flatnonzero(rise >= threshold)
    return int(hits[0]) if len(hits) else None


def hand_in_object_frame(hand_rot: np.ndarray, hand_trans: np.ndarray, object_rot: np.ndarray,
                         object_trans: np.ndarray, rest_wrist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MANO (global orientation [3], translation [3]) of a world-frame hand, re-expressed in the object frame.

    MANO rotates about the rest wrist J0, so v_world = R (v - J0) + J0 + t; the object maps
    v_world = R_o v_obj + t_o. Then R' = R_o^T R and t' = R_o^T (J0 + t - t_o) - J0.
    """
    r_obj = Rotation.from_rotvec(object_rot)
    rot = (r_obj.inv() * Rotation.from_rotvec(hand_rot)).as_rotvec()
    trans = r_obj.inv().apply(rest_wrist + hand_trans - object_trans) - rest_wrist
    return rot, trans
