import os
from pathlib import Path

from pipeline.steps.inputs import fingerprint, input_manifest, summary


def test_a_fingerprint_changes_with_a_file_and_ignores_special_files(tmp_path):
    root = tmp_path / "graspxl"
    (root / "a").mkdir(parents=True)
    (root / "a" / "mano_1.npy").write_bytes(b"x" * 10)
    os.mkfifo(root / "a" / "fifo")
    first = fingerprint(root)
    assert first["files"] == 1 and first["bytes"] == 10 and fingerprint(root) == first
    (root / "a" / "mano_1.npy").write_bytes(b"y" * 11)
    assert fingerprint(root)["sha256"] != first["sha256"]
    assert fingerprint(tmp_path / "absent") == {"path": str(tmp_path / "absent"), "missing": True}


def test_the_manifest_names_tracked_paths_and_leaves_out_empty_ones(tmp_path):
    (tmp_path / "MANO_RIGHT.pkl").write_bytes(b"pkl")
    named = {"ingest.graspxl_root": "data/embedded", "ingest.ycb_root": "",
             "hand.model": str(tmp_path / "MANO_RIGHT.pkl")}
    manifest = input_manifest(named, tracked={Path("data/embedded")})
    assert manifest["ingest.graspxl_root"] == {"path": "data/embedded", "tracked_by_dvc": True}
    assert "ingest.ycb_root" not in manifest and manifest["hand.model"]["files"] == 1


def test_the_summary_names_each_inputs_state():
    manifest = {"a": {"path": "x", "files": 3}, "b": {"path": "y", "tracked_by_dvc": True},
                "c": {"path": "z", "missing": True}}
    assert summary(manifest) == "a (3 files), b (tracked by DVC), c (missing)" and summary({}) == "none named"
