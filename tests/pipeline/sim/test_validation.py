from pathlib import Path

from pipeline.core import meshes
from pipeline.core.rejects import Rejects
from pipeline.grasp.optimize import GraspModel
from pipeline.grasp.synthesize import SynthSettings
from pipeline.objects.catalog import write_catalog
from pipeline.sim.collision import DecompositionSettings, decompose
from pipeline.sim.runner import MeshDepth, TrialRunner, ground_truth
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol
from pipeline.sim.validation import TrialCheck
from pipeline.steps.ingest import ingest
from pipeline.steps.synthesize import synthesize_dataset


def test_synthesis_with_the_trial_keeps_only_grasps_that_hold(tmp_path, open_hand):
    write_catalog(tmp_path, 2, seed=0, texture_size=16)
    tries = synthesize_dataset(tmp_path, GraspModel(open_hand), SynthSettings(attempts=2), tmp_path,
                               Rejects("synthesize"), validator=TrialCheck(open_hand))
    t = ingest(tmp_path, "original", None, "auto", open_hand, 0.005, 0.2, tmp_path)
    assert t.grasps.num_rows == sum(tries.column("passed").to_pylist()) > 0
    runner = TrialRunner(open_hand, Physics(), Protocol())
    objects = {o["object_id"]: o for o in t.objects.to_pylist()}
    for g in ground_truth(t.grasps):
        mesh = meshes.load_object_mesh(objects[g.object_id], Path(tmp_path))
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
        assert runner.trial(g, decompose(mesh, DecompositionSettings()).parts, MeshDepth(mesh)).hold_success
