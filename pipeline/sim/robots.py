"""MuJoCo Menagerie's hands as trial hands: where MANO's landmarks sit on one (RobotHand; the entries are in
pipeline.sim.hands), its kinematic model (a free-mounted hand with fingertip and palm sites) and its trial scene
with an object.

The models are read from the user's copy of mujoco_menagerie (simulate.menagerie_root); nothing is vendored.
MANO's palm frame (pipeline.sim.softhand.softhand_pose): origin at the wrist, y out of the palm, z towards the
middle finger's knuckle, x = y x z.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.sim.scene import Physics, add_object, configure, contact

MANO_TIPS = {"thumb": 16, "index": 17, "middle": 18, "ring": 19, "pinky": 20}  # joints21 indices


@dataclass(frozen=True)
class RobotHand:
    """Where MANO's landmarks are on one Menagerie hand, and how strongly its actuators drive in trials."""

    name: str
    file: str  # relative to the Menagerie root
    root: str  # the body that is mounted (free joint for retargeting, placed in trials)
    palm: str
    palm_axes: tuple  # MANO's palm x, y and z axes (each [3]) in the palm body's frame
    palm_origin: tuple  # [3] m, MANO's wrist in the palm body's frame
    tips: dict  # finger -> (body, offset [3] m of the fingertip in that body)
    links: dict  # body -> joints21 index of the MANO joint (PIP, DIP) at its origin
    fingers: dict  # body-name prefix -> finger, for the trial's finger count
    locked: tuple = ()  # joints retargeting keeps at 0 (Shadow's wrist)
    hidden: tuple = ()  # bodies whose geoms do not collide (Shadow's forearm, behind MANO's wrist)
    # chosen on the embedded default's train and val grasps (docs/design/robot-hands.md):
    actuator_gain: float = 1.0  # scale of Menagerie's kp and force range in trials
    link_weight: float = 0.0  # retargeting weight of the link targets (0: fingertips and palm only)




class RobotModelError(ValueError):
    """A Menagerie hand model that is missing or does not load."""


def load_spec(root: Path, hand: RobotHand) -> mujoco.MjSpec:
    """The hand's MJCF from the Menagerie root, as a spec."""
    path = Path(root) / hand.file
    if not path.is_file():
        raise RobotModelError(f"{path}: no {hand.name} hand model here; set simulate.menagerie_root to a copy of "
                              "mujoco_menagerie (it has shadow_hand/ and wonik_allegro/)")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise RobotModelError(f"{path}: {exc}") from None


def finger_of(hand: RobotHand, body: str) -> str:
    """The finger a body belongs to, or "palm"."""
    return next((finger for prefix, finger in hand.fingers.items() if body.startswith(prefix)), "palm")


def _add_sites(spec: mujoco.MjSpec, hand: RobotHand) -> None:
    """Fingertip, link and palm-frame sites (MANO's landmarks on the robot)."""
    for finger, (body, offset) in hand.tips.items():
        spec.body(body).add_site(name=f"tip_{finger}", pos=list(offset))
    for body in hand.links:
        spec.body(body).add_site(name=f"link_{body}")
    quat = Rotation.from_matrix(np.asarray(hand.palm_axes, float).T).as_quat(scalar_first=True)
    spec.body(hand.palm).add_site(name="palm_frame", pos=list(hand.palm_origin), quat=quat.tolist())


def kinematic_model(root: Path, hand: RobotHand) -> mujoco.MjModel:
    """The hand on a free joint ("mount"), with MANO's landmarks as sites, for retargeting."""
    spec = load_spec(root, hand)
    spec.body(hand.root).add_freejoint(name="mount")
    _add_sites(spec, hand)
    return spec.compile()


def robot_scene(root: Path, hand: RobotHand, parts: list, physics: Physics) -> mujoco.MjSpec:
    """The hand (its root fixed; place it with place_root) and the object: every collision geom named
    <finger>_<k> with the project's contact parameters, the hidden bodies' geoms off, the actuators scaled."""
    spec = load_spec(root, hand)
    configure(spec, physics)
    _add_sites(spec, hand)
    counts: dict[str, int] = {}
    shared = contact(physics, hand=True)
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            continue
        body = geom.parent.name
        if body in hand.hidden:
            geom.contype = geom.conaffinity = 0
            continue
        finger = finger_of(hand, body)
        counts[finger] = counts.get(finger, 0) + 1
        geom.name = f"{finger}_{counts[finger]}"
        for key, value in shared.items():
            setattr(geom, key, value)
        geom.solimp = [0.9, 0.95, 0.001, 0.5, 2.0]  # MuJoCo's default (Menagerie's hands soften theirs)
    for act in spec.actuators:
        act.gainprm[0] *= hand.actuator_gain
        act.biasprm[1] *= hand.actuator_gain
        act.forcerange = [hand.actuator_gain * act.forcerange[0], hand.actuator_gain * act.forcerange[1]]
    add_object(spec, parts, physics)
    return spec


def place_root(model: mujoco.MjModel, hand: RobotHand, position: np.ndarray, quat: np.ndarray) -> None:
    """Put the scene's hand root at position [3] and quat [4] (w first, object frame)."""
    body = model.body(hand.root).id
    model.body_pos[body], model.body_quat[body] = position, quat


def hinge_joints(model: mujoco.MjModel) -> list[int]:
    """The ids of the model's hinge joints."""
    return [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]


def straighten(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Every hinge of data at 0, or at its nearest limit: the straight hand."""
    joints = hinge_joints(model)
    data.qpos[model.jnt_qposadr[joints]] = np.clip(0.0, model.jnt_range[joints, 0], model.jnt_range[joints, 1])


def actuator_map(model: mujoco.MjModel, joints: list[int]) -> np.ndarray:  # -> [nu, J]
    """Per actuator, the joint coefficients of its target (one joint, or a fixed tendon's sum)."""
    column = {j: k for k, j in enumerate(joints)}
    out = np.zeros((model.nu, len(joints)))
    for a in range(model.nu):
        target = model.actuator_trnid[a, 0]
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
            out[a, column[target]] = 1.0
            continue
        start = model.tendon_adr[target]
        for w in range(start, start + model.tendon_num[target]):
            out[a, column[model.wrap_objid[w]]] = model.wrap_prm[w]
    return out


def closing_signs(model: mujoco.MjModel, hand: RobotHand, centre: tuple = (0.0, 0.04, 0.08),
                  min_cos: float = 0.3) -> dict[str, float]:
    """Per hinge joint name: +1 (or -1) when raising (lowering) it moves its finger's tip towards centre, a point
    in front of the palm (palm frame, m), with the hand straight; 0 for sideways joints and the palm's."""
    data = mujoco.MjData(model)
    straighten(model, data)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    palm = model.site("palm_frame").id
    frame = data.site_xmat[palm].reshape(3, 3)
    target = data.site_xpos[palm] + frame @ np.asarray(centre)
    out = {}
    for j in hinge_joints(model):
        finger, name = finger_of(hand, model.body(model.jnt_bodyid[j]).name), model.joint(j).name
        if finger not in hand.tips or name in hand.locked:
            out[name] = 0.0
            continue
        site = model.site(f"tip_{finger}").id
        jac = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jac, None, site)
        velocity = jac[:, model.jnt_dofadr[j]]
        towards = target - data.site_xpos[site]
        towards = towards / np.linalg.norm(towards) + frame[:, 1]
        cos = velocity @ towards / (np.linalg.norm(velocity) * np.linalg.norm(towards) + 1e-12)
        out[name] = 1.0 if cos > min_cos else -1.0 if cos < -min_cos else 0.0
    return out
