"""MuJoCo scenes (built with MjSpec): a fixed hand (hinged fingers, position or tendon actuators) and a free
object made of convex collision parts, in the object's frame."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pipeline.sim.capsule_hand import Bone, Hinge
from pipeline.sim.trial import HandControl

HAND_GROUP, OBJECT_GROUP = 1, 2  # contype / conaffinity bits: hand geoms touch object geoms, not each other


@dataclass(frozen=True)
class Physics:
    """Solver and contact parameters of every trial (params.yaml's simulate section documents each)."""

    timestep: float = 0.004  # s (DexGraspBench's)
    solver: str = "newton"  # newton | cg | pgs
    cone: str = "elliptic"  # elliptic | pyramidal
    friction: float = 1.5  # sliding friction of hand and object geoms (MuJoCo combines the two by max)
    torsional_friction: float = 0.05  # m, resists turning about the contact normal (used when condim >= 4)
    density: float = 400.0  # kg/m^3 of the object
    impratio: float = 10.0  # friction-to-normal impedance ratio: above 1 stops the slow slip of soft friction
    condim: int = 4  # contact dimensions: 3 sliding friction, 4 adds torsional, 6 rolling
    multiccd: bool = True  # several contact points per convex pair (MuJoCo's default since 3.x) instead of one
    contact_timeconst: float = 0.01  # s, MuJoCo solref of hand and object geoms and the pin (>= 2 timesteps)
    finger_kp: float = 5.0  # N m / rad of the finger position actuators (MANO-capsule hand)
    open_angle: float = 0.15  # rad the MANO-capsule hand's joints start opened from the grasp (the pre-grasp)
    squeeze: float = 0.1  # rad beyond the grasp's pose its actuators close to
    damping: float = 0.05  # N m s / rad of every finger joint
    armature: float = 0.002  # kg m^2 of every finger joint: MuJoCo scales contact stiffness by effective mass,
    # so near-massless phalanges sink deep into what they squeeze


def new_spec(physics: Physics) -> mujoco.MjSpec:
    """An empty scene: no gravity (trials add forces themselves), the solver and cone of physics."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False  # MjSpec reads angles (joint ranges) in degrees unless told
    configure(spec, physics)
    return spec


def configure(spec: mujoco.MjSpec, physics: Physics) -> None:
    """A scene's options: no gravity (trials add forces themselves), the timestep, solver and cone of physics."""
    spec.option.timestep = physics.timestep
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.solver = {"newton": mujoco.mjtSolver.mjSOL_NEWTON, "cg": mujoco.mjtSolver.mjSOL_CG,
                          "pgs": mujoco.mjtSolver.mjSOL_PGS}[physics.solver]
    spec.option.impratio = physics.impratio
    if not physics.multiccd:
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_MULTICCD
    spec.option.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
                        "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[physics.cone]


def contact(physics: Physics, hand: bool) -> dict:
    """Geom attributes shared by every hand geom (hand) or object geom: collision groups, friction, softness."""
    return {"contype": HAND_GROUP if hand else OBJECT_GROUP, "conaffinity": OBJECT_GROUP if hand else HAND_GROUP,
            "friction": [physics.friction, physics.torsional_friction, 0.0001],
            "solref": [physics.contact_timeconst, 1.0], "condim": physics.condim}


def _capsule(body, bone: Bone, origin: np.ndarray, physics: Physics, name: str) -> None:
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[bone.radius, 0, 0],
                  fromto=np.concatenate([bone.start - origin, bone.end - origin]).tolist(), density=1000.0,
                  rgba=[0.85, 0.7, 0.6, 1], **contact(physics, hand=True))


def add_capsule_hand(spec: mujoco.MjSpec, bones: list[Bone], hinges: list[Hinge], physics: Physics) -> None:
    """The MANO-capsule hand: palm capsules on a fixed body, each finger a chain of hinged bodies (angle 0: the
    grasp's pose), one position actuator per hinge."""
    root = spec.worldbody.add_body(name="hand")
    for k, bone in enumerate(b for b in bones if b.finger == "palm"):
        _capsule(root, bone, np.zeros(3), physics, f"palm_{k}")
    for finger in dict.fromkeys(h.finger for h in hinges):
        parent, origin = root, np.zeros(3)
        chain_bones = [b for b in bones if b.finger == finger]
        for hinge, bone in zip([h for h in hinges if h.finger == finger], chain_bones, strict=True):
            body = parent.add_body(name=f"{finger}_{hinge.index}", pos=(hinge.pos - origin).tolist())
            body.add_joint(name=f"{finger}_{hinge.index}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=hinge.axis.tolist(),
                           range=[-0.3, 1.6], damping=physics.damping, armature=physics.armature)
            _capsule(body, bone, hinge.pos, physics, f"{finger}_{hinge.index}")
            act = spec.add_actuator(name=f"{finger}_{hinge.index}", target=f"{finger}_{hinge.index}",
                                    trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=physics.finger_kp, kv=0.0)
            parent, origin = body, hinge.pos


def add_object(spec: mujoco.MjSpec, parts: list[tuple[np.ndarray, np.ndarray]], physics: Physics) -> None:
    """A free body "object" at the origin with one convex mesh geom per part (vertices [V, 3], faces [F, 3]),
    welded in place by the equality "pin" until a trial releases it."""
    body = spec.worldbody.add_body(name="object")
    body.add_freejoint(name="object")
    spec.add_equality(name="pin", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY, name1="object",
                      name2="world", solref=[physics.contact_timeconst, 1.0])
    for k, (verts, faces) in enumerate(parts):
        spec.add_mesh(name=f"part_{k}", uservert=np.asarray(verts, np.float64).ravel().tolist(),
                      userface=np.asarray(faces, np.int64).ravel().tolist())
        body.add_geom(name=f"object_{k}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"part_{k}",
                      density=physics.density, rgba=[0.4, 0.6, 0.9, 1], **contact(physics, hand=False))


def capsule_control(model: mujoco.MjModel, physics: Physics) -> HandControl:
    """The MANO-capsule hand's pre-grasp (every joint open_angle back) and closed (squeeze beyond) controls."""
    joints = [model.actuator_trnid[i, 0] for i in range(model.nu)]
    index = np.asarray([model.jnt_qposadr[j] for j in joints])
    ones = np.ones(len(joints))
    return HandControl(index, -physics.open_angle * ones, -physics.open_angle * ones, physics.squeeze * ones)
