import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.core import meshes
from pipeline.sim.capsule_hand import palm_normal
from pipeline.sim.hands import BUILT_IN, ROBOTS
from pipeline.sim.robots import hinge_joints
from pipeline.sim.runner import TrialRunner, ground_truth, scene_xml
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol, withdrawn


def _rates(runner, grasps, parts, depth):
    results = [runner.trial(g, parts, depth) for g in grasps]
    return np.mean([r.contact_success for r in results]), np.mean([r.hold_success for r in results]), results


def test_ground_truth_grasps_hold_and_perturbed_ones_do_not(box_grasps, open_hand):
    _, t, parts, depth = box_grasps
    runner = TrialRunner(open_hand, Physics(), Protocol())
    grasps = ground_truth(t.grasps)
    contact, hold, _ = _rates(runner, grasps, parts, depth)
    assert len(grasps) == 4 and contact >= 0.75 and hold >= 0.75
    into = [dataclasses.replace(g, hand_trans=g.hand_trans + 0.03 * palm_normal(runner.posed(g)[0], runner.side))
            for g in grasps]  # 3 cm along the palm's normal, into the object (2 cm left 8 mm in some grasps)
    turn = Rotation.from_euler("y", 90, degrees=True)
    turned = [dataclasses.replace(g, hand_rot=(Rotation.from_rotvec(g.hand_rot) * turn).as_rotvec()) for g in grasps]
    _, into_hold, into_results = _rates(runner, into, parts, depth)
    turned_contact, turned_hold, _ = _rates(runner, turned, parts, depth)
    assert into_hold <= hold - 0.5 and "penetration" in [r.failure for r in into_results]
    assert all((r.failure == "penetration") == (r.penetration > runner.protocol.max_penetration_m)
               for r in into_results)
    assert turned_contact <= 0.25 and turned_hold == 0


def test_a_nan_prediction_is_a_failed_trial(box_grasps, open_hand):
    _, t, parts, depth = box_grasps
    g = dataclasses.replace(ground_truth(t.grasps)[0], hand_trans=np.array([np.nan, 0, 0]))
    r = TrialRunner(open_hand, Physics(), Protocol()).trial(g, parts, depth)
    assert r.failure == "nan_prediction" and not r.contact_success and not r.hold_success


def test_a_saved_scene_loads_in_mujoco_with_the_textured_mesh(box_grasps, open_hand, tmp_path):
    root, t, parts, _ = box_grasps
    visual = meshes.load_object_mesh(t.objects.to_pylist()[0], Path(root))
    runner = TrialRunner(open_hand, Physics(), Protocol())
    for hand in BUILT_IN:
        xml, files = scene_xml(runner, ground_truth(t.grasps)[0], parts, hand, visual, f"{hand}_files")
        for name, data in files.items():
            (tmp_path / f"{hand}_files").mkdir(exist_ok=True)
            (tmp_path / f"{hand}_files" / name).write_bytes(data)
        (tmp_path / f"{hand}.xml").write_text(xml)
        model = mujoco.MjModel.from_xml_path(str(tmp_path / f"{hand}.xml"))
        assert model.ntex == 1 and model.geom("visual").contype == 0


def test_robot_hands_try_the_ground_truth_grasps_from_their_retargeted_pose(box_grasps, open_hand, menagerie):
    """Each Menagerie hand starts its trial at the retargeted joint angles (not the model's reference pose),
    inside its joint limits, and records a fingertip residual under a centimetre."""
    _, t, parts, depth = box_grasps
    runner = TrialRunner(open_hand, Physics(), Protocol(), menagerie_root=menagerie)
    for hand in ROBOTS:
        g = ground_truth(t.grasps)[0]
        placed = runner.place(g, parts, hand)
        model, control = placed.model, placed.control
        low, high = model.jnt_range[hinge_joints(model)].T
        assert ((low - 1e-9 <= control.grasp_qpos) & (control.grasp_qpos <= high + 1e-9)).all()
        assert ((low - 1e-9 <= control.open_qpos) & (control.open_qpos <= high + 1e-9)).all()
        assert np.abs(control.grasp_qpos - model.qpos0[control.qpos_index]).max() > 0.1  # a curled hand
        results = [runner.trial(g, parts, depth, hand) for g in ground_truth(t.grasps)]
        assert all(r.failure != "sim_warning" and r.retarget_residual_m < 0.01 for r in results), results
        assert any(r.contact_success for r in results), (hand, [r.failure for r in results])


def test_a_robot_hand_without_a_menagerie_root_says_what_it_needs(box_grasps, open_hand):
    _, t, parts, depth = box_grasps
    with pytest.raises(ValueError, match="simulate.menagerie_root"):
        TrialRunner(open_hand, Physics(), Protocol()).place(ground_truth(t.grasps)[0], parts, "shadow")


def test_withdrawn_stops_at_the_first_clear_position_or_at_its_reach():
    tried = []

    def place(back):
        tried.append(back)
        return back

    assert withdrawn(place, lambda back: 0.012 - back, 0.001, 0.04) == pytest.approx(0.015)
    assert tried == pytest.approx([0.0, 0.005, 0.01, 0.015])
    assert withdrawn(lambda back: back, lambda back: 1.0, 0.001, 0.04) == pytest.approx(0.04)
