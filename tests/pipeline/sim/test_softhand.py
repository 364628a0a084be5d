import mujoco
import numpy as np
import torch

from pipeline.hand import HandLayer
from pipeline.sim.capsule_hand import palm_side
from pipeline.sim.scene import HAND_GROUP, OBJECT_GROUP, Physics, new_spec
from pipeline.sim.softhand import add_softhand, softhand_pose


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
