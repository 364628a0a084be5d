import pytest

from pipeline.core import tables
from pipeline.sim.runner import GraspToTest
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol
from pipeline.steps import simulate as step


def _grasp() -> GraspToTest:
    return GraspToTest(variant="full", method="model", seed=0, grasp_id="g1", object_id="gone", split="test",
                       hand_rot=None, hand_pose=None, betas=None, hand_trans=None)


def test_an_object_whose_scene_cannot_be_built_gives_failed_trials_of_their_own_kind(tmp_path):
    obj = {"object_id": "gone", "mesh_path": "missing.obj", "scale_to_m": 1.0, "center_offset": [0.0, 0.0, 0.0]}
    job = step.TrialJob(runner=None, hands=("mano_capsule", "softhand"), base=tmp_path)
    rows = step._object_task(job, (obj, {"object_id": "gone", "part_paths": []}, [_grasp()]))
    assert [(r["hand"], r["failure"], r["hold_success"], r["contact_success"]) for r in rows] == [
        ("mano_capsule", "sim_error", False, False), ("softhand", "sim_error", False, False)]


def test_a_scene_asked_for_that_names_no_trial_is_refused_with_examples_of_what_exists(open_hand, tmp_path):
    empty = {name: tables.build_table(schema, tables.rows_to_columns(schema, []))
             for name, schema in (("objects", tables.OBJECTS), ("collision", tables.COLLISION))}
    with pytest.raises(ValueError, match=r"no trial 'full/model/nope' to save: give variant/method/grasp_id or a "
                                         r"grasp id, one of 1 such as full/model/g1"):
        step.saved_scenes(["full/model/nope"], [_grasp()], empty["objects"], empty["collision"], open_hand,
                          Physics(), Protocol(), tmp_path)
