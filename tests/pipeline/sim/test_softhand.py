import mujoco
import numpy as np
import torch

from pipeline.hand import HandLayer
from pipeline.sim.capsule_hand import palm_side
from pipeline.sim.scene import HAND_GROUP, OBJECT_GROUP, Physics, new_spec
from pipeline.sim.softhand import SoftHandSettings, add_softhand, softhand_control, softhand_pose


def test_the_wrist_frames_align_and_tilt_five_degrees_about_y(open_hand):
    with torch.no_grad():
        joints = HandLayer(open_hand)(torch.tensor([[0.3, -0.2, 0.1]]), torch.zeros(1, 45),
                                      transl=torch.tensor([[0.1, 0.0, 0.2]])).joints21[0].double().numpy()
    side = palm_side(joints)
    pos, rot = softhand_pose(joints, side, tilt_deg=0.0)
    np.testing.assert_allclose(pos, joints[0])
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(rot), 1)
    z = (joints[4] - joints[0]) / np.linalg.norm(joints[4] - joints[0])
    np.testing.assert_allclose(rot[:, 2], z, atol=1e-12)
    assert (joints[1] - joints[7]) @ rot[:, 0] < 0  # the index on -x, as the SoftHand's layout has it
    _, tilted = softhand_pose(joints, side, tilt_deg=5.0)
    assert np.isclose(np.degrees(np.arccos((np.trace(rot.T @ tilted) - 1) / 2)), 5.0)
    np.testing.assert_allclose((rot.T @ tilted)[1], [0, 1, 0], atol=1e-12)  # about the palm frame's y


def test_one_synergy_closes_every_finger_and_a_blocked_one_stops():
    spec = new_spec(Physics())
    add_softhand(spec, np.zeros(3), np.eye(3), Physics())
    spec.worldbody.add_geom(name="object_0", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.005, 0.01, 0.01],
                            pos=[-0.03, 0.025, 0.13], contype=OBJECT_GROUP, conaffinity=HAND_GROUP)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.ctrl[:] = 1.0
    mujoco.mj_step(model, data, nstep=400)
    q = {name: data.joint(f"{name}_0").qpos[0] for name in ("index", "middle", "ring", "pinky")}
    assert model.nu == 1 and q["index"] < 0.5 < min(q["middle"], q["ring"], q["pinky"])


def _closed(settings: SoftHandSettings) -> tuple[mujoco.MjModel, mujoco.MjData, dict]:
    """The free hand closed by full synergy from open, and its knuckle angles when open."""
    spec = new_spec(Physics())
    add_softhand(spec, np.zeros(3), np.eye(3), Physics(), settings)
    model = spec.compile()
    data = mujoco.MjData(model)
    control = softhand_control(model)
    data.qpos[control.qpos_index] = control.open_qpos
    mujoco.mj_forward(model, data)
    opened = {f: data.joint(f"{f}_knuckle").qpos[0] for f in ("index", "middle", "ring", "pinky")}
    opened["tip_gap"] = data.geom("pinky_2").xpos[0] - data.geom("index_2").xpos[0]
    data.ctrl[:] = 1.0
    mujoco.mj_step(model, data, nstep=500)
    return model, data, opened


def test_the_synergy_turns_the_thumb_in_front_of_the_palm_and_brings_the_spread_fingers_together():
    _, data, opened = _closed(SoftHandSettings(opposition_deg=60.0, spread_deg=8.0))
    np.testing.assert_allclose([opened["index"], opened["ring"], opened["pinky"]], np.radians(-8.0), atol=1e-9)
    assert np.isclose(data.joint("thumb_knuckle").qpos[0], np.radians(60.0), atol=np.radians(3.0))
    model, straight, _ = _closed(SoftHandSettings(opposition_deg=0.0))
    straight.qpos[:] = 0.0
    mujoco.mj_kinematics(model, straight)
    beside = straight.geom("thumb_1").xpos[1]
    straight.joint("thumb_knuckle").qpos[0] = np.radians(60.0)
    mujoco.mj_kinematics(model, straight)
    assert straight.geom("thumb_1").xpos[1] > beside + 0.02  # the knuckle turns the thumb in front of the palm
    for finger in ("index", "ring", "pinky"):
        assert abs(data.joint(f"{finger}_knuckle").qpos[0]) < np.radians(1.5)  # the abduction's spring balanced
    assert abs(data.joint("middle_knuckle").qpos[0]) < 1e-6  # the middle finger's is not coupled
    assert data.geom("pinky_2").xpos[0] - data.geom("index_2").xpos[0] < opened["tip_gap"]  # came together
