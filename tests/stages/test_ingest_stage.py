import os
import subprocess
import sys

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
    assert out.returncode == 1 and f"{tmp_path / 'absent'} does not exist" in out.stderr
    (tmp_path / "file").write_text("")
    out = run_stage("ingest", f"ingest.graspxl_root={tmp_path / 'file'}", f"ingest.out_dir={tmp_path / 'out'}")
    assert out.returncode == 1 and "GraspXL root is not a folder" in out.stderr


def test_help_lists_the_override_form():
    out = run_stage("synthesize", "--help")
    assert out.returncode == 0 and "synthesize.<key>=<value>" in out.stdout
