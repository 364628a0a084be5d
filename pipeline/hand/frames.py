"""A MANO hand moved between frames. MANO rotates about the rest wrist J0 and then translates, so a hand with
global rotation R and translation t maps v to R (v - J0) + J0 + t: moving it to another frame turns R and moves
the wrist J0 + t, not t. The numpy form serves ingest (world to object frame), the torch forms the regressor
(object to input camera and back)."""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial.transform import Rotation
from torch import Tensor


def hand_in_object_frame(hand_rot: np.ndarray, hand_trans: np.ndarray, object_rot: np.ndarray,
                         object_trans: np.ndarray, rest_wrist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MANO (global orientation [3], translation [3]) of a world-frame hand, re-expressed in the object frame.

    The object maps v_world = R_o v_obj + t_o, so R' = R_o^T R and t' = R_o^T (J0 + t - t_o) - J0.
    """
    r_obj = Rotation.from_rotvec(object_rot)
    rot = (r_obj.inv() * Rotation.from_rotvec(hand_rot)).as_rotvec()
    trans = r_obj.inv().apply(rest_wrist + hand_trans - object_trans) - rest_wrist
    return rot, trans


def to_camera(rot_obj: Tensor, transl_obj: Tensor, wrist_offset: Tensor, cam_to_object: Tensor) -> tuple:
    """MANO global rotation [N, 3, 3] and translation [N, 3] from the object frame to the camera frame.

    The wrist moves with the frame: t' = R_c (J0 + t) + t_c - J0, with [R_c | t_c] the object-to-camera map.
    """
    w2c = torch.linalg.inv(cam_to_object)
    rc, tc = w2c[:, :3, :3], w2c[:, :3, 3]
    wrist = torch.einsum("nij,nj->ni", rc, wrist_offset + transl_obj) + tc
    return rc @ rot_obj, wrist - wrist_offset


def to_object(rot_cam: Tensor, transl_cam: Tensor, wrist_offset: Tensor, cam_to_object: Tensor) -> tuple:
    """The inverse of to_camera: camera-frame MANO rotation and translation back in the object frame."""
    rc, tc = cam_to_object[:, :3, :3], cam_to_object[:, :3, 3]
    wrist = torch.einsum("nij,nj->ni", rc, wrist_offset + transl_cam) + tc
    return rc @ rot_cam, wrist - wrist_offset
