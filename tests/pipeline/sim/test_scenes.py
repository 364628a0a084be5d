"""MuJoCo scene hygiene, as mujoco_menagerie's model tests check it: every hand (Menagerie's too) with an object of
every generated family compiles and steps under control noise without a MuJoCo warning, and a trial that warns is
not scored."""

import dataclasses

import mujoco
import numpy as np
import pytest
import trimesh

from pipeline.grasp.optimize import GraspModel, GraspSettings
from pipeline.grasp.surface import ObjectSurface
from pipeline.grasp.synthesize import SynthSettings, final_tries, synthesize_grasps
from pipeline.objects.catalog import generate_object
from pipeline.objects.families import FAMILIES
from pipeline.sim.collision import DecompositionSettings, decompose
from pipeline.sim.hands import HANDS, MANO_CAPSULE
from pipeline.sim.runner import GraspToTest, MeshDepth, TrialRunner
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol, run_trial, sim_warnings


@pytest.fixture(scope="module")
def family_grasps(open_hand):
    """Per family: (a grasp of one generated object, its collision parts, its depth probe); a short optimisation,
    since a hand at or near the object is what the scenes need, not a grasp that passes."""
    quick = SynthSettings(attempts=1, retries=0, min_grasps=0, grasp=GraspSettings(steps=60))  # one try, pass or not
    model, out = GraspModel(open_hand), {}
    for family in FAMILIES:
        mesh, _ = generate_object(f"{family}_000", seed=0, texture_size=8)
        closed = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        closed.merge_vertices(merge_tex=True, merge_norm=True)
        surface = ObjectSurface(closed.vertices, closed.faces)
        tries = synthesize_grasps(model, surface, float(closed.vertices[:, 2].min()), quick)
        t = final_tries(tries)[0]
        g = GraspToTest("test", "test", -1, family, family, "", t.grasp.rot, t.grasp.pose - open_hand.hands_mean,
                        np.zeros(10), t.grasp.trans)
        out[family] = (g, decompose(closed, DecompositionSettings()).parts, MeshDepth(closed))
    return out


@pytest.mark.parametrize("hand", HANDS)
def test_every_hand_and_family_steps_without_warnings(family_grasps, open_hand, hand, request):
    root = None if HANDS[hand].built_in else request.getfixturevalue("menagerie")
    runner, rng = TrialRunner(open_hand, Physics(), Protocol(), menagerie_root=root), np.random.default_rng(0)
    for family, (g, parts, depth) in family_grasps.items():
        model = runner.place(g, parts, hand).model
        data = mujoco.MjData(model)
        low, high = model.actuator_ctrlrange.T if model.nu else (np.zeros(0), np.zeros(0))
        for _ in range(200):
            data.ctrl[:] = rng.uniform(low, high) if model.actuator_ctrllimited.all() else rng.normal(0, 0.5, model.nu)
            mujoco.mj_step(model, data)
        assert sim_warnings(data) == [], (family, hand)
        assert runner.trial(g, parts, depth, hand).failure != "sim_warning", (family, hand)


def test_a_trial_whose_simulation_warns_is_not_scored(family_grasps, open_hand):
    g, parts, _ = family_grasps["box"]
    placed = TrialRunner(open_hand, Physics(), Protocol()).place(g, parts, MANO_CAPSULE.name)
    model, control = placed.model, placed.control
    bad = dataclasses.replace(control, closed_ctrl=np.full_like(control.closed_ctrl, np.nan))
    result = run_trial(model, bad, Protocol())
    assert result.failure == "sim_warning" and not result.contact_success and not result.hold_success
    assert result.displacement == [] and result.rotation_deg == []
