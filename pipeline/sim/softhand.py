"""A SoftHand-like hand: a palm box and five capsule fingers sized like the QB SoftHand, every flexion joint
sprung open and pulled closed by one synergy tendon, so a blocked finger stops while the others close.

Frame (the palm frame of a right hand): y out of the palm (where the fingers close to), z along the fingers,
x = y x z (from the index towards the little finger); the origin is the wrist. Sizes are approximations of the
QB SoftHand (about 1.1 times an adult hand), not read from its URDF, which is not available here.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.sim.capsule_hand import flexion_axis, palm_normal
from pipeline.sim.scene import Physics, contact
from pipeline.sim.trial import HandControl

PALM_HALF = np.array([0.045, 0.013, 0.05])  # m, half-extents of the palm box; its centre is 5 cm up the z axis
FINGERS = {  # knuckle position in the palm frame, phalanx lengths (m)
    "index": ((-0.03, 0.0, 0.1), (0.045, 0.028, 0.024)),
    "middle": ((-0.01, 0.0, 0.102), (0.05, 0.031, 0.025)),
    "ring": ((0.01, 0.0, 0.1), (0.047, 0.029, 0.024)),
    "pinky": ((0.03, 0.0, 0.095), (0.038, 0.023, 0.021)),
}
THUMB_BASE, THUMB_LENGTHS = np.array([-0.045, 0.012, 0.03]), (0.045, 0.032, 0.027)
THUMB_DIRECTION = np.array([-0.75, 0.05, 0.66])  # out of the palm's side, towards the fingers
FINGER_RADIUS = 0.009


@dataclass(frozen=True)
class SoftHandSettings:
    """Synergy drive and joint springs; the 5 degree tilt about y is the paper's skew compensation."""

    stiffness: float = 0.3  # N m / rad, each flexion joint's spring towards open
    tendon_force: float = 30.0  # N at full synergy (each flexion joint's coefficient is its moment arm)
    moment_arm: float = 0.015  # m
    tilt_deg: float = 5.0
    max_withdraw: float = 0.04  # m the open hand may be moved back along its palm normal to clear the object


def _chain(root, name: str, base: np.ndarray, direction: np.ndarray, lengths, axis: np.ndarray, p: Physics,
           s: SoftHandSettings) -> list[str]:
    """A finger of capsule phalanges from base along direction, each hinged about axis; returns joint names."""
    parent, joints, pos = root, [], np.asarray(base, float)
    direction = direction / np.linalg.norm(direction)
    for k, length in enumerate(lengths):
        body = parent.add_body(name=f"{name}_{k}", pos=pos.tolist())
        body.add_joint(name=f"{name}_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis.tolist(), range=[0.0, 1.7],
                       stiffness=s.stiffness, damping=p.damping, armature=p.armature)
        end = direction * (length - (FINGER_RADIUS if k == len(lengths) - 1 else 0))
        body.add_geom(name=f"{name}_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[FINGER_RADIUS, 0, 0],
                      fromto=[0, 0, 0, *end.tolist()], density=1000.0, rgba=[0.2, 0.2, 0.2, 1], **contact(p, hand=True))
        joints.append(f"{name}_{k}")
        parent, pos = body, direction * length
    return joints


def add_softhand(spec: mujoco.MjSpec, position: np.ndarray, rotation: np.ndarray, p: Physics,
                 s: SoftHandSettings = SoftHandSettings()) -> None:
    """The hand fixed with its palm frame at position [3] and rotation [3, 3] (object frame)."""
    root = spec.worldbody.add_body(name="hand", pos=np.asarray(position).tolist(),
                                   quat=Rotation.from_matrix(rotation).as_quat(scalar_first=True).tolist())
    root.add_geom(name="palm_0", type=mujoco.mjtGeom.mjGEOM_BOX, size=PALM_HALF.tolist(), pos=[0, -0.005, PALM_HALF[2]],
                  density=1000.0, rgba=[0.2, 0.2, 0.2, 1], **contact(p, hand=True))
    tendon = spec.add_tendon(name="synergy")
    y, z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    for name, (knuckle, lengths) in FINGERS.items():
        for joint in _chain(root, name, np.asarray(knuckle), z, lengths, np.cross(z, y), p, s):
            tendon.wrap_joint(joint, s.moment_arm)
    palm_target = np.array([0.02, 0.04, 0.08])  # above the ring finger's base: where the thumb opposes
    thumb_axis = flexion_axis(THUMB_DIRECTION, THUMB_DIRECTION, (palm_target - THUMB_BASE) /
                              np.linalg.norm(palm_target - THUMB_BASE))
    for joint in _chain(root, "thumb", THUMB_BASE, THUMB_DIRECTION, THUMB_LENGTHS, thumb_axis, p, s):
        tendon.wrap_joint(joint, s.moment_arm)
    act = spec.add_actuator(name="synergy", target="synergy", trntype=mujoco.mjtTrn.mjTRN_TENDON)
    act.gainprm[0] = s.tendon_force
    act.ctrlrange = [0.0, 1.0]
    act.ctrllimited = 1


def softhand_pose(joints21: np.ndarray, side: float, tilt_deg: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """The palm frame's position [3] and rotation [3, 3] for a MANO hand posed at joints21 [21, 3]: the wrist
    frames aligned (origin at MANO's wrist, z towards the middle finger's knuckle, y the palm's normal,
    x = y x z), then turned tilt_deg about y (the paper's compensation of MANO's skew)."""
    z = joints21[4] - joints21[0]
    z = z / np.linalg.norm(z)
    y = palm_normal(joints21, side)
    y = y - (y @ z) * z
    y = y / np.linalg.norm(y)
    x = np.cross(y, z)
    frame = np.stack([x, y, z], axis=1)
    return joints21[0].copy(), frame @ Rotation.from_euler("y", tilt_deg, degrees=True).as_matrix()


def softhand_control(model: mujoco.MjModel) -> HandControl:
    """Open: every joint at its spring's rest; closed: full synergy."""
    joints = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    index = np.asarray([model.jnt_qposadr[j] for j in joints])
    return HandControl(index, np.zeros(len(joints)), np.zeros(model.nu), np.ones(model.nu))
