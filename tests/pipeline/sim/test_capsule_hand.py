import mujoco
import numpy as np
import torch

from pipeline.hand import HandLayer
from pipeline.sim.capsule_hand import FINGERS, PALM_BONES, capsule_hand, flexion_axis, palm_normal, palm_side
from pipeline.sim.scene import Physics, add_capsule_hand, new_spec


def _turn(axis: np.ndarray, v: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return (np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k) @ v


def test_flexion_axes_close_towards_the_palm_for_bent_and_straight_joints():
    towards = np.array([0.0, 1.0, 0.0])
    for child in (np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.5, 0.8])):  # straight, and already bent
        axis = flexion_axis(np.array([0.0, 0.0, 1.0]), child, towards)
        assert np.isclose(np.linalg.norm(axis), 1)
        assert _turn(axis, child / np.linalg.norm(child), 0.2) @ towards > child / np.linalg.norm(child) @ towards


def test_the_capsule_hand_closes_its_fingers_onto_the_palm_side(open_hand):
    layer = HandLayer(open_hand)
    with torch.no_grad():
        side = palm_side(layer(torch.zeros(1, 3), torch.zeros(1, 45)).joints21[0].double().numpy())  # curled
        flat = -torch.as_tensor(open_hand.hands_mean, dtype=torch.float32)[None]
        out = layer(torch.zeros(1, 3), flat)
    joints, verts = out.joints21[0].double().numpy(), out.vertices[0].double().numpy()
    bones, hinges = capsule_hand(joints, verts, open_hand.weights.argmax(1), side)
    assert len(bones) == len(PALM_BONES) + 3 * len(FINGERS) and len(hinges) == 15
    assert all(0.004 <= b.radius <= 0.02 for b in bones)
    spec = new_spec(Physics())
    add_capsule_hand(spec, bones, hinges, Physics())
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    normal, centre = palm_normal(joints, side), joints[[0, 1, 4, 7, 10]].mean(0)
    tips = lambda: np.array([data.geom(f"{f}_2").xpos for f in ("index", "middle", "ring", "pinky")])  # noqa: E731
    thumb_gap = lambda: np.linalg.norm(data.geom("thumb_2").xpos - joints[7])  # noqa: E731
    before, gap = (tips() - centre) @ normal, thumb_gap()
    data.qpos[:] = 0.4
    mujoco.mj_forward(model, data)
    assert ((tips() - centre) @ normal > before + 0.005).all()  # the flat hand's fingers curl towards the palm side
    assert thumb_gap() < gap  # and the thumb across the palm
