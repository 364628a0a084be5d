"""GraspXL-format sequences (100 Hz): approach from an open pre-grasp, close, then lift."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.core import camera

TABLE_TOP = 0.5  # GraspXL's world: the table top is at z = 0.5 m
OBJECT_XY = (1.0, 0.0)  # where the object rests on it
APPROACH_FRAMES, HOLD_FRAMES, LIFT_FRAMES = 60, 20, 40
BACK_OFF_M = 0.10  # the pre-grasp wrist sits this far back along the approach direction
LIFT_M = 0.12  # total lift


@dataclass(frozen=True)
class GraspPose:
    """A grasp in the object's frame: MANO global rotation (axis-angle), absolute pose and translation."""

    rot: np.ndarray  # [3]
    pose: np.ndarray  # [45] absolute axis-angle (flat hand mean)
    trans: np.ndarray  # [3]


def _world_hand(grasp: GraspPose, obj_rot: Rotation, obj_trans: np.ndarray, rest_wrist: np.ndarray):
    """MANO rotation and translation of the hand moved with an object pose (pivot about J0)."""
    rot = (obj_rot * Rotation.from_rotvec(grasp.rot)).as_rotvec()
    trans = obj_rot.apply(rest_wrist + grasp.trans) + obj_trans - rest_wrist
    return rot, trans


def grasp_sequence(object_id: str, grasp: GraspPose, open_pose: np.ndarray, hands_mean: np.ndarray,
                   rest_wrist: np.ndarray, approach: np.ndarray, object_trans: np.ndarray) -> dict:
    """A dict with exactly GraspXL's keys, shapes and dtypes (original release convention).

    The object rests at object_trans (identity rotation) until the lift, then rises with the hand.
    approach is the unit direction from the object towards where the hand comes from.
    """
    n = APPROACH_FRAMES + HOLD_FRAMES + LIFT_FRAMES
    alpha = np.concatenate([np.linspace(0.0, 1.0, APPROACH_FRAMES), np.ones(HOLD_FRAMES + LIFT_FRAMES)])
    lift = np.concatenate([np.zeros(APPROACH_FRAMES + HOLD_FRAMES), np.linspace(1, LIFT_FRAMES, LIFT_FRAMES)
                           * LIFT_M / LIFT_FRAMES])
    obj_trans = np.tile(object_trans, (n, 1)) + lift[:, None] * [0.0, 0.0, 1.0]
    rot, trans = _world_hand(grasp, Rotation.identity(), object_trans, rest_wrist)
    back = (1 - alpha)[:, None] * approach * BACK_OFF_M
    pose = (1 - alpha)[:, None] * open_pose + alpha[:, None] * grasp.pose
    hand = {"trans": (trans + back + (obj_trans - object_trans)).astype(np.float32),
            "rot": np.tile(rot, (n, 1)).astype(np.float32),
            "pose": (pose - hands_mean).astype(np.float32)}
    obj = {"trans": obj_trans.astype(np.float32), "rot": np.zeros((n, 3), np.float32),
           "angle": np.zeros((n, 1), np.float32)}
    return {"right_hand": hand, object_id: obj}


def input_camera(sequence: dict, object_id: str, rest_wrist: np.ndarray, radius: float) -> np.ndarray:
    """The canonical input camera [4, 4] of a GraspXL-format sequence dict (world frame)."""
    return camera.sequence_input_camera(sequence[object_id]["trans"][0], sequence["right_hand"]["trans"][0],
                                        rest_wrist, radius)
