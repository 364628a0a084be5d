"""One Menagerie hand ready for trials: its retargeter, its closing directions, and its scene with the current
object (compiled once per object; each grasp only moves the hand's root). At each grasp, fingers that start
inside the object are opened until they do not, then the hand is withdrawn until its palm does not."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from pipeline.sim.retarget import Retargeted, Retargeter, Weights
from pipeline.sim.robots import (
    RobotHand,
    actuator_map,
    closing_signs,
    finger_of,
    hinge_joints,
    kinematic_model,
    place_root,
    robot_scene,
)
from pipeline.sim.scene import Physics
from pipeline.sim.trial import HandControl, Protocol, deepest_contact, geom_owners, hand_object_contacts, withdrawn

MAX_WITHDRAW = 0.04  # m the open hand may be moved back along its palm normal to clear the object
FREE_STEP, FREE_STEPS = 0.05, 10  # rad a finger inside the object is opened by per step, and at most how often


class RobotRig:
    """Retargets MANO grasps to one robot hand and places it, driven by its actuators, in the object's scene."""

    def __init__(self, root: Path, hand: RobotHand, physics: Physics, protocol: Protocol) -> None:
        self.root, self.hand, self.physics, self.protocol = Path(root), hand, physics, protocol
        kinematics = kinematic_model(self.root, hand)
        self.retargeter = Retargeter(kinematics, hand, Weights(link=hand.link_weight))
        self.signs = closing_signs(kinematics, hand)
        self._parts: list | None = None

    def _scene(self, parts: list) -> None:
        """Compile the scene of the object made of parts, unless it is the current one."""
        if parts is self._parts:
            return
        self.model = robot_scene(self.root, self.hand, parts, self.physics).compile()
        self.joints = hinge_joints(self.model)
        self.names = [self.model.joint(j).name for j in self.joints]
        self.qadr = self.model.jnt_qposadr[self.joints]
        self.low, self.high = self.model.jnt_range[self.joints, 0], self.model.jnt_range[self.joints, 1]
        self.drive = actuator_map(self.model, self.joints)
        self.fingers = np.array([finger_of(self.hand, self.model.body(self.model.jnt_bodyid[j]).name)
                                 for j in self.joints])  # [J] each joint's finger
        self.owners = geom_owners(self.model)
        self._parts = parts

    def _ctrl(self, q: np.ndarray) -> np.ndarray:  # [J] -> [nu]
        lo, hi = self.model.actuator_ctrlrange[:, 0], self.model.actuator_ctrlrange[:, 1]
        return np.clip(self.drive @ q, lo, hi)

    def _withdraw(self, pose: Retargeted, normal: np.ndarray, grasp: np.ndarray) -> None:
        """Move the root back along the palm's normal [3] in steps until the hand at grasp [J] is no deeper in
        the object than the protocol allows (or MAX_WITHDRAW is reached)."""
        data = mujoco.MjData(self.model)

        def place(back: float) -> mujoco.MjData:
            place_root(self.model, self.hand, pose.mount_position - back * normal, pose.mount_quat)
            data.qpos[self.qadr] = grasp
            mujoco.mj_forward(self.model, data)
            return data

        withdrawn(place, lambda d: deepest_contact(self.model, d, self.owners), self.protocol.max_penetration_m,
                  MAX_WITHDRAW)

    def _free_fingers(self, pose: Retargeted, grasp: np.ndarray, sign: np.ndarray) -> np.ndarray:
        """grasp [J] with each finger that is deeper in the object than the protocol allows opened along its
        closing directions sign [J], FREE_STEP at a time (at most FREE_STEPS times), until it is not: the robot's
        links are thicker than MANO's, so a finger MANO threads through a handle starts inside it."""
        data = mujoco.MjData(self.model)
        place_root(self.model, self.hand, pose.mount_position, pose.mount_quat)
        grasp = grasp.copy()
        for _ in range(FREE_STEPS):
            data.qpos[self.qadr] = grasp
            mujoco.mj_forward(self.model, data)
            deep = {part for part, dist in hand_object_contacts(self.model, data, self.owners)
                    if -dist > self.protocol.max_penetration_m and part != "palm"}
            if not deep:
                break
            mask = np.isin(self.fingers, sorted(deep))
            grasp[mask] = np.clip(grasp[mask] - FREE_STEP * sign[mask], self.low[mask], self.high[mask])
        return grasp

    def placed(self, joints21: np.ndarray, position: np.ndarray, frame: np.ndarray, parts: list
               ) -> tuple[mujoco.MjModel, HandControl, np.ndarray]:
        """The compiled scene with the hand retargeted to MANO joints21 [21, 3] (palm frame at position [3],
        frame [3, 3]), its trial control, and the fingertip residuals [F] (m)."""
        self._scene(parts)
        pose = self.retargeter.solve(joints21, position, frame)
        grasp = np.array([pose.joints[name] for name in self.names])
        sign = np.array([self.signs[name] for name in self.names])
        grasp = self._free_fingers(pose, grasp, sign)
        self._withdraw(pose, frame[:, 1], grasp)
        opened = np.clip(grasp - self.physics.open_angle * sign, self.low, self.high)
        closed = np.clip(grasp + self.physics.squeeze * sign, self.low, self.high)
        control = HandControl(self.qadr, opened, self._ctrl(opened), self._ctrl(closed), grasp)
        return self.model, control, pose.residual
