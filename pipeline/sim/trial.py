"""The trial protocol: reject a hand inside the object at the grasp, close the hand from its pre-grasp on the
weightless object (held in place while the fingers close), count the fingers touching it (the paper's rule),
then release it and hold against a force along +-x, +-y, +-z (the stricter rule). A trial whose simulation warns
(bad accelerations, a full contact buffer, ...) is not scored: it fails as "sim_warning"."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import mujoco
import numpy as np

log = logging.getLogger("grasplat.sim")
# MuJoCo's warnings go to the log instead of a MUJOCO_LOG.TXT in the working folder; data.warning still counts them
mujoco.set_mju_user_warning(lambda message: log.warning("MuJoCo: %s", message))

FINGER_NAMES = ("thumb", "index", "middle", "ring", "pinky")
DIRECTIONS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.float64)


@dataclass(frozen=True)
class Protocol:
    """Durations, forces and thresholds of a trial."""

    close_time: float = 0.3  # s to ramp the actuators from the pre-grasp to closed
    settle_time: float = 0.1  # s held closed before contacts are read, and again after the object's release
    hold_time: float = 0.5  # s per direction
    hold_force_g: float = 1.0  # force along each direction, in object weights (1: gravity turned six ways)
    max_penetration_m: float = 0.01  # m of hand inside the object at the start: failure "penetration"
    min_fingers: int = 2  # the paper's rule: at least two fingers touch
    max_displacement_m: float = 0.02  # m the object may move in a hold
    max_rotation_deg: float = 15.0  # degrees the object may turn in a hold
    early_exit: bool = True  # skip the holds once the contact rule has failed (they cannot succeed)


@dataclass(frozen=True)
class HandControl:
    """How a trial drives a hand: the finger joints' pre-grasp angles and the actuator controls at the
    pre-grasp and fully closed."""

    qpos_index: np.ndarray  # [J] qpos addresses of the finger joints
    open_qpos: np.ndarray  # [J] their angles at the pre-grasp
    open_ctrl: np.ndarray  # [nu]
    closed_ctrl: np.ndarray  # [nu]
    grasp_qpos: np.ndarray | None = None  # [J] the finger joints at the grasp (None: the model's qpos0)


@dataclass
class TrialResult:
    """What a trial measured; failure is "" on success of both rules."""

    contact_success: bool
    hold_success: bool
    failure: str  # "" | nan_prediction | penetration | few_contacts | pushed_out | dropped | sim_warning | sim_error
    contacts: dict = field(default_factory=dict)  # finger -> touches after closing
    penetration: float = 0.0  # m, at the start
    displacement: list = field(default_factory=list)  # m per direction
    rotation_deg: list = field(default_factory=list)
    sim_seconds: float = 0.0
    retarget_residual_m: float = float("nan")  # median fingertip distance to MANO's (robot hands only)

    @staticmethod
    def invalid(failure: str, penetration: float = float("nan")) -> "TrialResult":
        return TrialResult(False, False, failure, {f: False for f in FINGER_NAMES}, penetration, [], [], 0.0)


def sim_warnings(data: mujoco.MjData) -> list[str]:
    """The MuJoCo warnings raised so far in data (e.g. mjWARN_BADQACC), by name."""
    return [mujoco.mjtWarning(i).name for i, w in enumerate(data.warning) if w.number > 0]


def _unscored(result: TrialResult, data: mujoco.MjData) -> TrialResult:
    """result, failed as "sim_warning" (neither rule passes) when its simulation raised a warning."""
    if sim_warnings(data):
        result.contact_success = result.hold_success = False
        result.failure, result.displacement, result.rotation_deg = "sim_warning", [], []
    return result


def geom_owners(model: mujoco.MjModel) -> list[str]:
    """Per geom: its finger ("palm" or a finger name), "object", or "" (neither)."""
    out = []
    for i in range(model.ngeom):
        name = model.geom(i).name
        out.append("object" if name.startswith("object") else name.split("_")[0] if name else "")
    return out


def hand_object_contacts(model: mujoco.MjModel, data: mujoco.MjData, owners: list[str]) -> list[tuple[str, float]]:
    """(hand part, signed distance) of every active contact between the hand and the object."""
    out = []
    for c in data.contact[:data.ncon]:
        a, b = owners[c.geom1], owners[c.geom2]
        if (a == "object") != (b == "object") and "" not in (a, b):
            out.append((b if a == "object" else a, float(c.dist)))
    return out


def deepest_contact(model: mujoco.MjModel, data: mujoco.MjData, owners: list[str]) -> float:
    """How deep (m) the hand's geoms are in the object's, 0 when apart."""
    return max([0.0] + [-d for _, d in hand_object_contacts(model, data, owners)])


Placed = TypeVar("Placed")
WITHDRAW_STEP = 0.005  # m between the positions a hand is tried at while it is moved back to clear the object


def withdrawn(place: Callable[[float], Placed], depth: Callable[[Placed], float], limit: float, reach: float) -> Placed:
    """The first of place(0), place(WITHDRAW_STEP), ... place(reach) (metres back) whose depth (m) in the object
    is at most limit, else the last."""
    for k in range(int(round(reach / WITHDRAW_STEP)) + 1):
        placed = place(k * WITHDRAW_STEP)
        if depth(placed) <= limit:
            break
    return placed


def _rotation_deg(q0: np.ndarray, q1: np.ndarray) -> float:
    return math.degrees(2 * math.acos(min(1.0, abs(float(q0 @ q1)))))


def run_trial(model: mujoco.MjModel, hand: HandControl, protocol: Protocol,
              penetration: float | None = None) -> TrialResult:
    """One trial of the compiled scene (hand fixed, object free at its start, the hand's joints at the grasp's
    pose: hand.grasp_qpos, or qpos0): penetration check at the grasp, then from the pre-grasp close, squeeze and
    hold.

    penetration, when given, is the hand's measured depth in the object (e.g. of its mesh), used instead of the
    simulated geoms' deepest contact."""
    data = mujoco.MjData(model)
    if hand.grasp_qpos is not None:
        data.qpos[hand.qpos_index] = hand.grasp_qpos
    owners = geom_owners(model)
    mujoco.mj_forward(model, data)
    depth = penetration if penetration is not None else deepest_contact(model, data, owners)
    if depth > protocol.max_penetration_m:
        return TrialResult.invalid("penetration", depth)
    obj = _object_dofs(model)
    pinned = data.qpos[obj[0]].copy()
    close_hand(model, data, hand, protocol)
    settle = max(1, round(protocol.settle_time / model.opt.timestep))
    touching = {part for part, dist in hand_object_contacts(model, data, owners) if dist < 1e-3}
    contacts = {f: f in touching for f in FINGER_NAMES}
    contact_ok = sum(contacts.values()) >= protocol.min_fingers
    result = TrialResult(contact_ok, False, "", contacts, depth, [], [], float(data.time))
    if not contact_ok and protocol.early_exit:
        result.failure = "few_contacts"
        return _unscored(result, data)
    data.eq_active[model.equality("pin").id] = 0
    mujoco.mj_step(model, data, nstep=settle)  # released: it settles between the fingers, or is pushed out
    if np.linalg.norm(data.qpos[obj[0]][:3] - pinned[:3]) > protocol.max_displacement_m:
        result.failure = "pushed_out"
    elif not sim_warnings(data):
        _hold(model, data, protocol, result)
        if not contact_ok:
            result.hold_success, result.failure = False, "few_contacts"
    return _unscored(result, data)


def close_hand(model: mujoco.MjModel, data: mujoco.MjData, hand: HandControl, protocol: Protocol) -> None:
    """From the pre-grasp, close the hand over close_time on the object held in place, then settle."""
    data.qpos[hand.qpos_index] = hand.open_qpos
    steps = max(1, round(protocol.close_time / model.opt.timestep))
    settle = max(1, round(protocol.settle_time / model.opt.timestep))
    data.eq_active[model.equality("pin").id] = 1  # the object is held, so the first finger cannot push it away
    for k in range(steps + settle):
        data.ctrl[:] = hand.open_ctrl + (hand.closed_ctrl - hand.open_ctrl) * min(1.0, (k + 1) / steps)
        mujoco.mj_step(model, data)


def _object_dofs(model: mujoco.MjModel) -> tuple[slice, slice]:
    """qpos and qvel slices of the object's free joint."""
    joint = model.body_jntadr[model.body("object").id]
    q, v = model.jnt_qposadr[joint], model.jnt_dofadr[joint]
    return slice(q, q + 7), slice(v, v + 6)


def _hold(model: mujoco.MjModel, data: mujoco.MjData, protocol: Protocol, result: TrialResult) -> None:
    body = model.body("object").id
    qadr = _object_dofs(model)[0].start
    start = mujoco.MjData(model)
    mujoco.mj_copyData(start, model, data)
    force = protocol.hold_force_g * 9.81 * float(model.body_subtreemass[body])
    steps = max(1, round(protocol.hold_time / model.opt.timestep))
    pos0, quat0 = data.qpos[qadr:qadr + 3].copy(), data.qpos[qadr + 3:qadr + 7].copy()
    for direction in DIRECTIONS:
        mujoco.mj_copyData(data, model, start)
        data.xfrc_applied[body, :3] = force * direction
        mujoco.mj_step(model, data, nstep=steps)
        result.displacement.append(float(np.linalg.norm(data.qpos[qadr:qadr + 3] - pos0)))
        result.rotation_deg.append(_rotation_deg(quat0, data.qpos[qadr + 3:qadr + 7]))
        result.sim_seconds += steps * model.opt.timestep
        if sim_warnings(data):
            return  # unscored by run_trial
    result.hold_success = (max(result.displacement) < protocol.max_displacement_m and
                           max(result.rotation_deg) < protocol.max_rotation_deg)
    if not result.hold_success:
        result.failure = "dropped"
