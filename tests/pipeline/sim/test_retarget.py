"""Retargeting MANO to Menagerie's hands: an open hand and a real GraspXL grasp land inside the robots' joint
limits with fingertips within a centimetre (median), the palm frame where MANO's is, and pinches kept."""

import numpy as np
import pytest
import torch

from pipeline.hand import HandLayer
from pipeline.ingest.graspxl import read_sequence
from pipeline.sim.capsule_hand import palm_side
from pipeline.sim.hands import ROBOTS
from pipeline.sim.retarget import Retargeter, Weights
from pipeline.sim.robots import MANO_TIPS, hinge_joints, kinematic_model
from pipeline.sim.softhand import softhand_pose


def _joints(layer: HandLayer, rot, pose, trans) -> np.ndarray:  # -> [21, 3]
    t = lambda a: torch.as_tensor(np.asarray(a, np.float32))[None]  # noqa: E731
    with torch.no_grad():
        return layer(t(rot), t(pose), None, t(trans)).joints21[0].double().numpy()


@pytest.fixture(scope="module")
def hands(open_hand):
    """(layer, palm side, {name: open hand's joints21, graspxl's joints21})."""
    layer = HandLayer(open_hand)
    curled = _joints(layer, np.zeros(3), np.zeros(45), np.zeros(3))
    flat = _joints(layer, [0.3, -0.2, 0.1], -open_hand.hands_mean, [0.1, 0.0, 0.05])
    return layer, palm_side(curled), {"open": flat}


@pytest.fixture(scope="module")
def graspxl_joints(hands, graspxl_example):
    """The last frame of one real GraspXL sequence (the original convention), posed."""
    path = sorted((graspxl_example / "mano_dataset_1" / "large").glob("*/mano_1.npy"))[0]
    seq = read_sequence(path, path.parent.name)
    return _joints(hands[0], seq.hand_rot[-1], seq.hand_pose[-1], seq.hand_trans[-1])


def _check(joints21: np.ndarray, side: float, root, name: str) -> np.ndarray:
    """Retarget joints21 to the named hand; assert limits and the palm; return the fingertip residuals."""
    hand = ROBOTS[name]
    model = kinematic_model(root, hand)
    position, frame = softhand_pose(joints21, side, 0.0)
    pose = Retargeter(model, hand, Weights(link=hand.link_weight)).solve(joints21, position, frame)
    for j in hinge_joints(model):
        low, high = model.jnt_range[j]
        assert low - 1e-9 <= pose.joints[model.joint(j).name] <= high + 1e-9, model.joint(j).name
    assert all(pose.joints[n] == 0.0 for n in hand.locked)
    assert np.isclose(np.linalg.norm(pose.mount_quat), 1.0)
    assert pose.residual.shape == (len(hand.tips),) and np.isfinite(pose.residual).all()
    return pose.residual


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_an_open_hand_retargets_inside_the_limits_within_a_centimetre(hands, menagerie, name):
    _, side, posed = hands
    residual = _check(posed["open"], side, menagerie, name)
    assert np.median(residual) < 0.01, residual


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_a_graspxl_grasp_retargets_inside_the_limits_within_a_centimetre(hands, graspxl_joints, menagerie, name):
    residual = _check(graspxl_joints, hands[1], menagerie, name)
    assert np.median(residual) < 0.01, residual


def test_the_robot_s_fingertips_are_mano_s_at_the_solution(hands, graspxl_joints, menagerie):
    """The reported residual is the distance of the model's own tip sites to MANO's tips, not a solver estimate."""
    import mujoco

    hand = ROBOTS["shadow"]
    model = kinematic_model(menagerie, hand)
    position, frame = softhand_pose(graspxl_joints, hands[1], 0.0)
    pose = Retargeter(model, hand, Weights()).solve(graspxl_joints, position, frame)
    data = mujoco.MjData(model)
    mount = model.jnt_qposadr[model.joint("mount").id]
    data.qpos[mount:mount + 3], data.qpos[mount + 3:mount + 7] = pose.mount_position, pose.mount_quat
    for name, angle in pose.joints.items():
        data.qpos[model.joint(name).qposadr[0]] = angle
    mujoco.mj_kinematics(model, data)
    tips = np.array([data.site(f"tip_{f}").xpos for f in hand.tips])
    expected = np.linalg.norm(tips - graspxl_joints[[MANO_TIPS[f] for f in hand.tips]], axis=1)
    assert np.allclose(expected, pose.residual, atol=1e-9)
