"""Retargeting a posed MANO hand to a robot hand: damped Gauss-Newton over the robot's mount pose and hinge
angles (MuJoCo's forward kinematics and site Jacobians), clamped to the joint limits, matching fingertip
positions, thumb-to-fingertip vectors (so a pinch stays a pinch), the palm frame and, where a hand asks for
them, MANO's finger joints on the robot's links."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.sim.robots import MANO_TIPS, RobotHand, hinge_joints, straighten


@dataclass(frozen=True)
class Weights:
    """Weight of each residual term (metres, or radians for the palm's rotation)."""

    tip: float = 1.0
    vector: float = 0.5  # thumb tip to each other fingertip
    palm: float = 0.3  # palm-frame origin at MANO's wrist
    rotation: float = 0.02  # palm-frame axes on MANO's
    link: float = 0.0  # robot link origins on MANO's PIP and DIP joints


@dataclass(frozen=True)
class Retargeted:
    """A robot hand's pose for one MANO grasp."""

    joints: dict  # hinge joint name -> angle (rad)
    mount_position: np.ndarray  # [3] m, the root body in the object's frame
    mount_quat: np.ndarray  # [4] w first
    residual: np.ndarray  # [F] m, each fingertip's distance to MANO's


class Retargeter:
    """Solves robot poses for MANO grasps on one hand's kinematic model (robots.kinematic_model)."""

    def __init__(self, model: mujoco.MjModel, hand: RobotHand, weights: Weights, iterations: int = 60,
                 damping: float = 1e-4) -> None:
        self.model, self.hand, self.weights = model, hand, weights
        self.data = mujoco.MjData(model)
        self.iterations, self.damping = iterations, damping
        self.fingers = list(hand.tips)
        self.tips = [model.site(f"tip_{f}").id for f in self.fingers]
        self.links = [(model.site(f"link_{body}").id, k) for body, k in hand.links.items()]
        self.palm = model.site("palm_frame").id
        mount = model.joint("mount").id
        self.mount_q = model.jnt_qposadr[mount]
        locked = {model.joint(name).dofadr[0] for name in hand.locked}
        self.active = np.array([d for d in range(model.nv) if d not in locked])
        self.hinges = hinge_joints(model)
        self.qadr = model.jnt_qposadr[self.hinges]
        self.low, self.high = model.jnt_range[self.hinges, 0], model.jnt_range[self.hinges, 1]

    def _jacobian(self, site: int) -> np.ndarray:  # -> [3, nv] position, [3, nv] rotation
        jp, jr = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.data, jp, jr, site)
        return jp, jr

    def _terms(self, joints21: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The weighted residual [R] and its Jacobian [R, active dofs] at the current pose."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        w, d = self.weights, self.data
        target = joints21[[MANO_TIPS[f] for f in self.fingers]]
        at = d.site_xpos[self.tips]
        jac = [self._jacobian(s)[0] for s in self.tips]
        res, rows = [w.tip * (at - target).ravel()], [w.tip * np.concatenate(jac)]
        thumb = self.fingers.index("thumb")
        for k in range(len(self.tips)):
            if k != thumb:
                res.append(w.vector * ((at[k] - at[thumb]) - (target[k] - target[thumb])))
                rows.append(w.vector * (jac[k] - jac[thumb]))
        if w.link > 0:
            for site, k in self.links:
                res.append(w.link * (d.site_xpos[site] - joints21[k]))
                rows.append(w.link * self._jacobian(site)[0])
        jp, jr = self._jacobian(self.palm)
        res.append(w.palm * (d.site_xpos[self.palm] - joints21[0]))
        rows.append(w.palm * jp)
        turn = Rotation.from_matrix(d.site_xmat[self.palm].reshape(3, 3) @ frame.T).as_rotvec()
        res.append(w.rotation * turn)
        rows.append(w.rotation * jr)
        return np.concatenate(res), np.concatenate(rows)[:, self.active]

    def _mount_at(self, position: np.ndarray, frame: np.ndarray) -> None:
        """The mount pose that puts the straight hand's palm frame at position [3], frame [3, 3]."""
        d, q = self.data, self.mount_q
        mujoco.mj_resetData(self.model, d)
        straighten(self.model, d)
        d.qpos[q:q + 7] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        mujoco.mj_kinematics(self.model, d)
        site_rot, site_pos = d.site_xmat[self.palm].reshape(3, 3), d.site_xpos[self.palm].copy()
        root = frame @ site_rot.T
        d.qpos[q + 3:q + 7] = Rotation.from_matrix(root).as_quat(scalar_first=True)
        d.qpos[q:q + 3] = position - root @ site_pos

    def solve(self, joints21: np.ndarray, position: np.ndarray, frame: np.ndarray) -> Retargeted:
        """The robot pose for MANO joints21 [21, 3] with its palm frame at position [3], frame [3, 3]."""
        joints21 = np.asarray(joints21, np.float64)
        self._mount_at(position, frame)
        step = np.zeros(self.model.nv)
        for _ in range(self.iterations):
            res, jac = self._terms(joints21, frame)
            hessian = jac.T @ jac + self.damping * np.eye(jac.shape[1])
            step[self.active] = np.linalg.solve(hessian, -jac.T @ res)
            mujoco.mj_integratePos(self.model, self.data.qpos, step, 1.0)
            self.data.qpos[self.qadr] = np.clip(self.data.qpos[self.qadr], self.low, self.high)
        mujoco.mj_kinematics(self.model, self.data)
        at = self.data.site_xpos[self.tips]
        residual = np.linalg.norm(at - joints21[[MANO_TIPS[f] for f in self.fingers]], axis=1)
        q = self.data.qpos
        return Retargeted({self.model.joint(j).name: float(q[a]) for j, a in zip(self.hinges, self.qadr, strict=True)},
                          q[self.mount_q:self.mount_q + 3].copy(), q[self.mount_q + 3:self.mount_q + 7].copy(),
                          residual)
