"""A robot hand's rig compiles one scene per object, moves only the hand's root per grasp, opens fingers that
start inside the object, and leaves the hand at the grasp no deeper in it than the protocol allows (or withdrawn
as far as it may go)."""

import mujoco
import numpy as np

from pipeline.sim.hands import ROBOTS
from pipeline.sim.robot_rig import MAX_WITHDRAW, RobotRig
from pipeline.sim.runner import TrialRunner, ground_truth
from pipeline.sim.scene import Physics
from pipeline.sim.softhand import softhand_pose
from pipeline.sim.trial import Protocol, deepest_contact, geom_owners


def test_one_scene_per_object_and_the_hand_seated_at_each_grasp(box_grasps, open_hand, menagerie):
    _, t, parts, _ = box_grasps
    runner, protocol = TrialRunner(open_hand, Physics(), Protocol()), Protocol()
    rig = RobotRig(menagerie, ROBOTS["shadow"], Physics(), protocol)
    models, roots = [], []
    for g in ground_truth(t.grasps):
        joints21 = runner.posed(g)[0]
        position, frame = softhand_pose(joints21, runner.side, 0.0)
        model, control, residual = rig.placed(joints21, position, frame, parts)
        models.append(model)
        roots.append(model.body("rh_forearm").pos.copy())
        data = mujoco.MjData(model)
        data.qpos[control.qpos_index] = control.grasp_qpos
        mujoco.mj_forward(model, data)
        pose = rig.retargeter.solve(joints21, position, frame)
        solved = np.array([pose.joints[n] for n in rig.names])
        sign = np.array([rig.signs[n] for n in rig.names])
        assert ((control.grasp_qpos - solved) * sign <= 1e-12).all()  # fingers only ever opened from the solve
        back = np.linalg.norm(model.body("rh_forearm").pos - pose.mount_position)
        assert deepest_contact(model, data, geom_owners(model)) <= protocol.max_penetration_m or \
            np.isclose(back, MAX_WITHDRAW)
        assert residual.shape == (5,)
    assert all(m is models[0] for m in models) and len({tuple(r) for r in roots}) == len(roots)
    assert rig.placed(joints21, position, frame, list(parts))[0] is not models[0]  # another object: a new scene
