"""A SoftHand-like hand: a palm box and five capsule fingers laid out like the QB SoftHand, driven by one
synergy tendon against joint springs, so a blocked finger stops while the others close.

Frame (the palm frame of a right hand): y out of the palm (where the fingers close to), z along the fingers,
x = y x z (from the index towards the little finger); the origin is the wrist. The layout follows the public
QB SoftHand description (its MuJoCo transcription, qbhand_full_right.xml, BSD-3): knuckles 20 mm apart, the
index and ring 7 mm and the little finger 12 mm below the middle finger's knuckle, the thumb's base 44 mm to
the index side, 46.5 mm below and 16 mm in front of it; each finger a 9 mm knuckle link (abduction) and three
phalanges, each rolling joint pair (two hinges of 0-45 degrees) merged into one hinge of 0-90 degrees. The
synergy couplings of the real hand: every flexion joint, the thumb's knuckle (it turns the thumb in front of
the palm) and the finger knuckles' abduction (the spread fingers come together as the hand closes; they stay
sprung, so an object can still push them aside).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.sim.capsule_hand import flexion_axis, palm_normal
from pipeline.sim.scene import Physics, contact
from pipeline.sim.trial import HandControl

PALM_HALF = np.array([0.045, 0.013, 0.05])  # m, half-extents of the palm box; its centre is 5 cm up the z axis
KNUCKLE_LINK = 0.009  # m from a finger's abduction hinge to its first flexion hinge
FINGERS = {  # knuckle position in the palm frame, phalanx lengths (m), abduction sign (+1: adducts towards +x)
    "index": ((-0.03, 0.0, 0.095), (0.030, 0.022, 0.033), 1.0),
    "middle": ((-0.01, 0.0, 0.102), (0.030, 0.022, 0.033), 0.0),
    "ring": ((0.01, 0.0, 0.095), (0.030, 0.022, 0.033), -1.0),
    "pinky": ((0.03, 0.0, 0.090), (0.022, 0.022, 0.033), -1.0),
}
THUMB_BASE, THUMB_KNUCKLE, THUMB_LENGTHS = np.array([-0.054, 0.016, 0.0555]), 0.0255, (0.022, 0.033)
THUMB_DIRECTION = np.array([-0.75, 0.05, 0.66])  # out of the palm's side, towards the fingers
FINGER_RADIUS = 0.009
FLEXION_RANGE = (0.0, math.pi / 2)
ABDUCTION_RANGE = 0.1785  # rad either way, the SoftHand's knuckle limit


@dataclass(frozen=True)
class SoftHandSettings:
    """Synergy drive and joint springs; the 5 degree tilt about y is the paper's skew compensation."""

    stiffness: float = 0.3  # N m / rad, each flexion joint's spring towards open
    tendon_force: float = 30.0  # N at full synergy (each flexion joint's coefficient is its moment arm)
    moment_arm: float = 0.015  # m
    tilt_deg: float = 5.0
    opposition_deg: float = 90.0  # the thumb knuckle's turn at full synergy when nothing blocks it (its range)
    spread_deg: float = 5.0  # each side finger's abduction at rest (not in the URDF); the synergy brings it to 0
    knuckle_stiffness: float = 0.6  # N m / rad of the thumb knuckle's and the abduction hinges' springs
    max_withdraw: float = 0.04  # m the open hand may be moved back along its palm normal to clear the object


def _capsule(body, name: str, end: np.ndarray, physics: Physics) -> None:
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[FINGER_RADIUS, 0, 0],
                  fromto=[0, 0, 0, *end.tolist()], density=1000.0, rgba=[0.2, 0.2, 0.2, 1],
                  **contact(physics, hand=True))


def _knuckle(root, name: str, base: np.ndarray, axis: np.ndarray, limits: tuple[float, float], rest: float,
             link: np.ndarray, physics: Physics, s: SoftHandSettings):
    """A knuckle body at base, hinged about axis and sprung to rest (rad), with a link capsule to link [3]."""
    body = root.add_body(name=f"{name}_knuckle", pos=np.asarray(base, float).tolist())
    body.add_joint(name=f"{name}_knuckle", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis.tolist(), range=list(limits),
                   stiffness=s.knuckle_stiffness, springref=rest, damping=physics.damping, armature=physics.armature)
    _capsule(body, f"{name}_knuckle", link, physics)
    return body


def _chain(parent, name: str, base: np.ndarray, direction: np.ndarray, lengths, axis: np.ndarray, physics: Physics,
           s: SoftHandSettings) -> list[str]:
    """A finger of capsule phalanges from base along direction, each hinged about axis; returns joint names."""
    joints, pos = [], np.asarray(base, float)
    direction = direction / np.linalg.norm(direction)
    for k, length in enumerate(lengths):
        body = parent.add_body(name=f"{name}_{k}", pos=pos.tolist())
        body.add_joint(name=f"{name}_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis.tolist(),
                       range=list(FLEXION_RANGE), stiffness=s.stiffness, damping=physics.damping,
                       armature=physics.armature)
        _capsule(body, f"{name}_{k}", direction * (length - (FINGER_RADIUS if k == len(lengths) - 1 else 0)), physics)
        joints.append(f"{name}_{k}")
        parent, pos = body, direction * length
    return joints


def _coupling(angle: float, s: SoftHandSettings) -> float:
    """The tendon coefficient (m) that turns a sprung knuckle by angle (rad) at full synergy."""
    return angle * s.knuckle_stiffness / s.tendon_force


def add_softhand(spec: mujoco.MjSpec, position: np.ndarray, rotation: np.ndarray, physics: Physics,
                 s: SoftHandSettings = SoftHandSettings()) -> None:
    """The hand fixed with its palm frame at position [3] and rotation [3, 3] (object frame)."""
    root = spec.worldbody.add_body(name="hand", pos=np.asarray(position).tolist(),
                                   quat=Rotation.from_matrix(rotation).as_quat(scalar_first=True).tolist())
    root.add_geom(name="palm_0", type=mujoco.mjtGeom.mjGEOM_BOX, size=PALM_HALF.tolist(), pos=[0, -0.005, PALM_HALF[2]],
                  density=1000.0, rgba=[0.2, 0.2, 0.2, 1], **contact(physics, hand=True))
    tendon = spec.add_tendon(name="synergy")
    y, z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    spread = math.radians(s.spread_deg)
    for name, (base, lengths, sign) in FINGERS.items():
        knuckle = _knuckle(root, name, np.asarray(base), (sign or 1.0) * y, (-ABDUCTION_RANGE, ABDUCTION_RANGE),
                           -spread * abs(sign), KNUCKLE_LINK * z, physics, s)
        if sign:
            tendon.wrap_joint(f"{name}_knuckle", _coupling(spread, s))
        for joint in _chain(knuckle, name, KNUCKLE_LINK * z, z, lengths, np.cross(z, y), physics, s):
            tendon.wrap_joint(joint, s.moment_arm)
    direction = THUMB_DIRECTION / np.linalg.norm(THUMB_DIRECTION)
    thumb = _knuckle(root, "thumb", THUMB_BASE, -z, FLEXION_RANGE, 0.0, (THUMB_KNUCKLE - FINGER_RADIUS) * direction,
                     physics, s)
    tendon.wrap_joint("thumb_knuckle", _coupling(math.radians(s.opposition_deg), s))
    first = THUMB_BASE + THUMB_KNUCKLE * direction
    palm_target = np.array([0.02, 0.04, 0.08])  # above the ring finger's base: where the thumb opposes
    axis = flexion_axis(direction, direction, (palm_target - first) / np.linalg.norm(palm_target - first))
    for joint in _chain(thumb, "thumb", THUMB_KNUCKLE * direction, direction, THUMB_LENGTHS, axis, physics, s):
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
    return HandControl(index, model.qpos_spring[index].copy(), np.zeros(model.nu), np.ones(model.nu))
