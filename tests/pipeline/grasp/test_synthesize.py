import numpy as np
import pytest
import trimesh

from pipeline.core.meshes import MeshError
from pipeline.grasp.optimize import GraspModel
from pipeline.grasp.surface import ObjectSurface
from pipeline.grasp.synthesize import SynthSettings, final_tries, synthesize_grasps
from pipeline.grasp.target import load_grasp_object
from pipeline.objects.catalog import generate_object


@pytest.fixture(scope="module")
def model(open_hand):
    return GraspModel(open_hand)


def _surface(object_id: str) -> ObjectSurface:
    mesh, _ = generate_object(object_id, 0, 16)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    tm.merge_vertices(merge_tex=True, merge_norm=True)
    return ObjectSurface(tm.vertices, tm.faces)


@pytest.mark.parametrize("object_id", ["box_000", "cylinder_001"])
def test_box_and_cylinder_grasps_pass(model, object_id):
    surface = _surface(object_id)
    tries = synthesize_grasps(model, surface, float(surface.vertices[:, 2].min()), SynthSettings(attempts=2))
    finals = final_tries(tries)
    assert len(finals) == 2 and all(t.quality.passed for t in finals)
    for t in finals:
        q = t.quality
        assert q.touching[0] and sum(q.touching[1:]) >= 2 and q.max_penetration <= 0.002
        assert np.linalg.norm(t.approach) == pytest.approx(1.0)
    assert not np.allclose(finals[0].approach, finals[1].approach)  # attempts come from different directions


def test_object_too_large_for_the_hand_gets_no_grasp(model):
    big = trimesh.creation.box((0.4, 0.4, 0.4))
    surface = ObjectSurface(big.vertices, big.faces)
    assert synthesize_grasps(model, surface, -0.2, SynthSettings(attempts=1, candidates=8)) == []


def test_degenerate_mesh_is_refused(tmp_path):
    path = tmp_path / "flat.obj"
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\nf 1 2 3\nf 2 4 3\n")
    with pytest.raises(MeshError, match="degenerate"):
        load_grasp_object("flat", path)


def test_a_validator_filters_grasps(model):
    surface = _surface("box_000")
    table = float(surface.vertices[:, 2].min())
    calls = []

    def refuse_first(t):
        calls.append(t.candidate)
        return "dropped in the trial" if len(calls) == 1 else None

    tries = synthesize_grasps(model, surface, table, SynthSettings(attempts=1, validate=refuse_first))
    assert tries[0].quality.reason == "validator: dropped in the trial" and not tries[0].quality.passed
    assert final_tries(tries)[0].quality.passed and len(calls) == len(tries)


def test_an_object_too_large_is_rejected_with_a_reason(tmp_path, model):
    from pipeline.core.rejects import Rejects
    from pipeline.steps.synthesize import synthesize_dataset

    folder = tmp_path / "object_dataset" / "large" / "crate"
    folder.mkdir(parents=True)
    trimesh.creation.box((0.4, 0.4, 0.4)).export(folder / "crate.obj")
    rejects = Rejects("synthesize")
    tries = synthesize_dataset(tmp_path, model, SynthSettings(attempts=1, candidates=8), tmp_path, rejects)
    assert tries.num_rows == 0
    assert rejects.rows[0][1] == "crate" and "no pinch across the object fits the hand" in rejects.rows[0][3]


def test_attempts_are_added_until_min_grasps_have_passed(model):
    surface = _surface("box_000")
    tries = synthesize_grasps(model, surface, float(surface.vertices[:, 2].min()),
                              SynthSettings(attempts=1, min_grasps=3))
    finals = final_tries(tries)
    assert [t.attempt for t in finals] == [1, 2, 3] and all(t.quality.passed for t in finals)
    assert len({t.candidate for t in tries}) == len(tries)  # every try from its own direction


def test_an_object_with_fewer_than_min_grasps_is_rejected_without_sequences(tmp_path, model):
    from pipeline.core.rejects import Rejects
    from pipeline.steps.synthesize import synthesize_dataset

    folder = tmp_path / "object_dataset" / "large" / "box_000"
    folder.mkdir(parents=True)
    mesh, _ = generate_object("box_000", 0, 16)
    trimesh.Trimesh(mesh.vertices, mesh.faces).export(folder / "box_000.obj")
    seen = []

    def only_the_first(obj):
        def check(t):
            seen.append(t)
            return None if len(seen) == 1 else "dropped in the trial"
        return check

    rejects = Rejects("synthesize")
    settings = SynthSettings(attempts=2, retries=0, candidates=8, min_grasps=3)
    tries = synthesize_dataset(tmp_path, model, settings, tmp_path, rejects, validator=only_the_first)
    assert sum(tries.column("passed").to_pylist()) == 1 and tries.num_rows > 3  # extra attempts were made
    assert set(tries.column("sequence_file").to_pylist()) == {""}
    assert not list((tmp_path / "mano_dataset_1").rglob("*.npy"))
    assert rejects.rows[0][1] == "box_000" and "only 1 grasps passed" in rejects.rows[0][3]
    assert "synthesize.min_grasps=3" in rejects.rows[0][3]
