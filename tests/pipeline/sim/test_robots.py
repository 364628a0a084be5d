"""Menagerie's hands as trial hands: MANO's palm frame sits where the module says on each, the closing directions
curl the fingers towards the palm, tendon-driven joints are driven through their tendons, and the trial scene
names its collision geoms by finger."""

import mujoco
import numpy as np
import pytest

from pipeline.sim.hands import ROBOTS
from pipeline.sim.robots import (
    RobotModelError,
    actuator_map,
    closing_signs,
    finger_of,
    hinge_joints,
    kinematic_model,
    load_spec,
    place_root,
    robot_scene,
    straighten,
)
from pipeline.sim.scene import Physics
from pipeline.sim.trial import geom_owners

BOX = (np.array([[x, y, z] for x in (-.02, .02) for y in (-.02, .02) for z in (-.02, .02)]),  # a 4 cm cube
       np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],
                 [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]))


def _straight(model: mujoco.MjModel) -> mujoco.MjData:
    """The hand straight (hinges at 0, or the nearest limit) on an identity mount."""
    data = mujoco.MjData(model)
    mount = model.jnt_qposadr[model.joint("mount").id]
    data.qpos[mount:mount + 7] = [0, 0, 0, 1, 0, 0, 0]
    straighten(model, data)
    mujoco.mj_kinematics(model, data)
    return data


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_mano_s_palm_frame_points_to_the_middle_finger_and_out_of_the_palm(menagerie, name):
    hand = ROBOTS[name]
    model = kinematic_model(menagerie, hand)
    data = _straight(model)
    frame, origin = data.site("palm_frame").xmat.reshape(3, 3), data.site("palm_frame").xpos
    along = data.site("tip_middle").xpos - origin
    assert frame[:, 2] @ along / np.linalg.norm(along) > 0.99  # z: wrist to the straight middle finger
    assert 0.15 < np.linalg.norm(along) < 0.25  # the wrist sits a hand's length below the tip
    signs = closing_signs(model, hand)
    assert all(signs[n] == 0.0 for n in hand.locked)
    for finger in hand.tips:  # each finger has joints that close it, and closing moves the tip to the palm's side
        site = model.site(f"tip_{finger}").id
        joints = [j for j in hinge_joints(model) if signs[model.joint(j).name] != 0
                  and finger_of(hand, model.body(model.jnt_bodyid[j]).name) == finger]
        assert joints, finger
        jac = np.zeros((3, model.nv))
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jac, None, site)
        velocity = sum(signs[model.joint(j).name] * jac[:, model.jnt_dofadr[j]] for j in joints)
        assert velocity @ frame[:, 1] > 0, finger  # y: out of the palm


def test_the_shadow_hand_s_coupled_joints_are_driven_through_their_tendon(menagerie):
    model = robot_scene(menagerie, ROBOTS["shadow"], [BOX], Physics()).compile()
    joints = hinge_joints(model)
    drive = actuator_map(model, joints)
    names = [model.joint(j).name for j in joints]
    row = drive[model.actuator("rh_A_FFJ0").id]
    assert {names[k]: c for k, c in enumerate(row) if c} == {"rh_FFJ1": 1.0, "rh_FFJ2": 1.0}
    assert (drive[model.actuator("rh_A_FFJ3").id] == np.eye(len(joints))[names.index("rh_FFJ3")]).all()


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_the_scene_names_collision_geoms_by_finger_and_moves_the_root(menagerie, name):
    hand = ROBOTS[name]
    model = robot_scene(menagerie, hand, [BOX], Physics()).compile()
    owners = set(geom_owners(model)) - {""}
    assert owners == {"object", "palm", *hand.tips}
    assert all(model.geom_contype[g] == 0 for g in range(model.ngeom)
               if model.body(model.geom_bodyid[g]).name in hand.hidden)
    place_root(model, hand, np.array([0.1, 0.2, 0.3]), np.array([0.0, 1.0, 0.0, 0.0]))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    assert np.allclose(data.body(hand.root).xpos, [0.1, 0.2, 0.3])


def test_a_missing_hand_model_names_the_file_and_the_param(tmp_path):
    with pytest.raises(RobotModelError, match=r"wonik_allegro/right_hand.xml: no allegro hand model here; set "
                                              r"simulate.menagerie_root"):
        load_spec(tmp_path, ROBOTS["allegro"])
    (tmp_path / "wonik_allegro").mkdir()
    (tmp_path / "wonik_allegro" / "right_hand.xml").write_text("<mujoco><worldbody><body")
    with pytest.raises(RobotModelError, match="right_hand.xml"):
        load_spec(tmp_path, ROBOTS["allegro"])
