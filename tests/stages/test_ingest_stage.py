import importlib
import os
import subprocess
import sys

import pyarrow.parquet as pq
import pytest

from tests.conftest import ROOT


def run_stage(name: str, *overrides: str, cwd=ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", f"stages.{name}", *overrides], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def exit_line(stage: str, *args: str, capsys) -> tuple[int, str]:
    """Run stage's main in-process: its exit status and the one line it printed (or exited with)."""
    module = importlib.import_module(f"stages.{stage}")
    with pytest.raises(SystemExit) as exit_info:
        module.main(list(args))
    code, err = exit_info.value.code, capsys.readouterr().err.strip()
    if isinstance(code, str):
        return 1, code
    assert len(err.splitlines()) == 1, err
    return code, err


def test_ingest_runs_alone_on_the_graspxl_example(graspxl_example, tmp_path):
    out = run_stage("ingest", f"ingest.graspxl_root={graspxl_example}", f"ingest.out_dir={tmp_path}")
    assert out.returncode == 0, out.stderr
    assert "6 objects, 28 sequences (4340 frames), 28 grasps, 0 rejects" in out.stderr
    assert pq.read_table(tmp_path / "grasps.parquet").num_rows == 28


def test_bad_override_and_missing_root_fail_clearly(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    code, line = exit_line("ingest", "ingest.no_such_key=1", capsys=capsys)
    assert code == 2 and "unknown parameter 'ingest.no_such_key'" in line
    code, line = exit_line("ingest", f"ingest.graspxl_root={tmp_path / 'absent'}", f"ingest.out_dir={tmp_path}",
                           capsys=capsys)
    assert code == 1 and f"{tmp_path / 'absent'} does not exist" in line
    (tmp_path / "file").write_text("")
    code, line = exit_line("ingest", f"ingest.graspxl_root={tmp_path / 'file'}",
                           f"ingest.out_dir={tmp_path / 'out'}", capsys=capsys)
    assert code == 1 and "GraspXL root is not a folder" in line


def test_help_lists_the_override_form(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    with pytest.raises(SystemExit) as exit_info:
        importlib.import_module("stages.synthesize").main(["--help"])
    assert exit_info.value.code == 0 and "synthesize.<key>=<value>" in capsys.readouterr().out
