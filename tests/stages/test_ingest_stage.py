import os
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq

from tests.conftest import ROOT


def run_stage(name: str, *overrides: str, cwd=ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", f"stages.{name}", *overrides], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_ingest_runs_alone_on_the_graspxl_example(graspxl_example, tmp_path):
    out = run_stage("ingest", f"ingest.graspxl_root={graspxl_example}", f"ingest.out_dir={tmp_path}")
    assert out.returncode == 0, out.stderr
    assert "6 objects, 28 sequences (4340 frames), 28 grasps, 0 rejects" in out.stderr
    assert pq.read_table(tmp_path / "grasps.parquet").num_rows == 28


def test_bad_override_and_missing_root_fail_clearly(tmp_path):
    out = run_stage("ingest", "ingest.no_such_key=1")
    assert out.returncode == 2 and "unknown parameter 'ingest.no_such_key'" in out.stderr
    out = run_stage("ingest", f"ingest.graspxl_root={tmp_path / 'absent'}", f"ingest.out_dir={tmp_path}")
    assert out.returncode == 1 and "GraspXL root is not a folder" in out.stderr


def test_help_lists_the_override_form():
    out = run_stage("synthesize", "--help")
    assert out.returncode == 0 and "synthesize.<key>=<value>" in out.stdout


def _expanding_root(root) -> None:
    """One good object and sequence, and inputs that would expand into gigabytes if read naively."""
    from tests.pipeline.core.hostile_pickles import array
    from tests.pipeline.core.test_meshes import _textured_trimesh, _with_ihdr_size
    from tests.pipeline.ingest.corpus import add_object, save_sequence, sequence_dict

    add_object(root, "good_a")
    save_sequence(root, "good_a", 1, sequence_dict("good_a"))
    frames = sequence_dict("good_a")
    frames["right_hand"]["trans"] = [[0.0, 0.0, 0.0]] * 10**6  # 10^6 frames, one row in the file
    save_sequence(root, "good_a", 2, frames)
    declared = sequence_dict("good_a")
    declared["right_hand"]["pose"] = array((10**7, 45), np.dtype("f4"), b"")  # 1.8 GB declared, nothing behind
    save_sequence(root, "good_a", 3, declared)
    glb = root / "object_dataset" / "large" / "bomb" / "bomb.glb"
    glb.parent.mkdir(parents=True)
    _textured_trimesh().export(glb)
    glb.write_bytes(_with_ihdr_size(glb.read_bytes(), 12000, 12000))
    huge = root / "object_dataset" / "large" / "huge" / "huge.obj"
    huge.parent.mkdir(parents=True)
    with open(huge, "wb") as fh:
        fh.truncate(200 * 2**20)  # a 200 MB file, sparse on disk
    zero = root / "object_dataset" / "large" / "zero"
    zero.mkdir(parents=True)
    (zero / "zero.obj").symlink_to("/dev/zero")


def test_ingest_of_inputs_that_expand_stays_under_1_gb(tmp_path):
    root, out = tmp_path / "root", tmp_path / "tables"
    _expanding_root(root)
    # VmHWM is this process's own peak; ru_maxrss would carry the forking parent's (Linux keeps it over exec)
    script = ("import runpy, sys\nsys.argv = ['stages.ingest'] + sys.argv[1:]\ntry:\n"
              "    runpy.run_module('stages.ingest', run_name='__main__')\nfinally:\n"
              "    peak = [ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')][0]\n"
              "    print('PEAK_KB', peak, file=sys.stderr)\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, "-c", script, f"ingest.graspxl_root={root}", f"ingest.out_dir={out}"],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    peak_kb = int(res.stderr.split("PEAK_KB")[-1].split()[0])
    assert peak_kb < 2**20, f"peak RSS {peak_kb / 2**10:.0f} MB"
    reasons = {r["item"]: r["reason"] for r in pq.read_table(out / "rejects.parquet").to_pylist()}
    assert "over ingest.max_frames=100000" in reasons["good_a/mano_dataset_1/2"]
    assert "needs 1800000000 bytes" in reasons["good_a/mano_dataset_1/3"]
    assert "over the pixel limit" in reasons["bomb"] and "over ingest.max_file_mb=128" in reasons["huge"]
    assert "not a regular file" in reasons["zero"]
    assert pq.read_table(out / "grasps.parquet").column("sequence_id").to_pylist() == ["good_a/mano_dataset_1/1"]
