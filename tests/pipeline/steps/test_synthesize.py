import hashlib

import numpy as np
import pyarrow.compute as pc
import pytest
from PIL import Image

from pipeline.core import camera
from pipeline.core.rejects import Rejects
from pipeline.core.safe_pickle import load_npy
from pipeline.grasp.optimize import GraspModel
from pipeline.grasp.synthesize import SynthSettings
from pipeline.objects.catalog import write_catalog
from pipeline.steps.ingest import ingest
from pipeline.steps.synthesize import synthesize_dataset


@pytest.fixture(scope="module")
def synthesized(tmp_path_factory, open_hand):
    root = tmp_path_factory.mktemp("synth")
    write_catalog(root, 2, seed=0, texture_size=16)
    rejects = Rejects("synthesize")
    tries = synthesize_dataset(root, GraspModel(open_hand), SynthSettings(attempts=2), root, rejects,
                               root / "sheets")
    return root, tries, rejects


def test_sequences_have_graspxl_keys_shapes_and_dtypes(synthesized, graspxl_example):
    root, _, rejects = synthesized
    assert not rejects.rows
    real = load_npy(next(graspxl_example.glob("mano_dataset_1/large/*/mano_1.npy")))
    files = sorted(root.glob("mano_dataset_1/large/*/mano_*.npy"))
    assert [f.name for f in files] == ["mano_1.npy", "mano_2.npy"] * 2
    for f in files:
        ours = load_npy(f)
        object_id = f.parent.name
        assert set(ours) == {"right_hand", object_id}
        real_obj = next(k for k in real if k != "right_hand")
        for ours_group, real_group in ((ours["right_hand"], real["right_hand"]), (ours[object_id], real[real_obj])):
            assert set(ours_group) == set(real_group)
            for key, arr in ours_group.items():
                assert arr.dtype == real_group[key].dtype and arr.shape[1:] == real_group[key].shape[1:]


def test_ingest_reads_them_back_exactly(synthesized, open_hand):
    root, tries, _ = synthesized
    result = ingest(root, "original", None, "auto", open_hand, 0.005, 0.2, root)
    assert result.rejects.num_rows == 0 and result.grasps.num_rows == 4
    assert set(result.objects.column("source").to_pylist()) == {"embedded"}
    written = tries.filter(pc.not_equal(tries.column("sequence_file"), "")).to_pandas()
    written = written.sort_values(["object_id", "attempt"])
    grasps = result.grasps.to_pandas().sort_values(["object_id", "attempt"])
    for col in ("hand_rot", "hand_trans", "input_camera"):
        np.testing.assert_allclose(np.stack(grasps[col]), np.stack(written[col]), atol=1e-5)
    np.testing.assert_allclose(np.stack(grasps.hand_pose), np.stack(written.hand_pose) - open_hand.hands_mean,
                               atol=1e-5)


def test_hand_enters_the_input_image_from_the_bottom_right(synthesized, open_hand):
    root, tries, _ = synthesized
    for row in tries.filter(pc.not_equal(tries.column("sequence_file"), "")).to_pylist():
        seq = load_npy(root / row["sequence_file"])
        object_id = next(k for k in seq if k != "right_hand")
        c2w = np.array(row["input_camera"]).reshape(4, 4)
        wrist = seq["right_hand"]["trans"][0] + open_hand.rest_joints()[0]
        pix = camera.project(np.stack([seq[object_id]["trans"][0], wrist]), c2w, 256, 256, camera.INPUT_FOV_DEG)
        assert pix[1, 0] > pix[0, 0] and pix[1, 1] > pix[0, 1]


def test_contact_sheets_are_written(synthesized):
    root, _, _ = synthesized
    sheets = sorted((root / "sheets").glob("*.png"))
    assert [p.stem for p in sheets] == ["box_000", "cylinder_001"]
    img = np.asarray(Image.open(sheets[0]))
    assert img.shape[0] > 300 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50


def test_same_settings_give_same_bytes_in_process_and_in_worker_processes(tmp_path, open_hand):
    digests = []
    for run, workers in (("a", 1), ("b", 2)):
        write_catalog(tmp_path / run, 2, seed=0, texture_size=16)
        synthesize_dataset(tmp_path / run, GraspModel(open_hand), SynthSettings(attempts=1), tmp_path / run,
                           Rejects("synthesize"), workers=workers)
        digests.append([hashlib.sha256(p.read_bytes()).hexdigest()
                        for p in sorted((tmp_path / run / "mano_dataset_1").rglob("*.npy"))])
    assert len(digests[0]) == 2 and digests[0] == digests[1]
