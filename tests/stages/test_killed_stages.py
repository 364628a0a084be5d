"""kill -9 of a stage run alone over an older complete run: its folder then holds the complete old set or the
complete new one, never a mix (#19)."""

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time

from tests.conftest import ROOT
from tests.stages.test_ingest_stage import run_stage


def _hashes(folder) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _killed(seconds: float, name: str, *overrides: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", f"stages.{name}", *overrides], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(seconds)
    proc.send_signal(signal.SIGKILL)
    proc.wait()


def _check_kills(name: str, out, old: tuple[str, ...], new: tuple[str, ...], times: tuple[float, ...]) -> None:
    assert run_stage(name, *new, f"{name}.out_dir={out}").returncode == 0
    new_set = _hashes(out)
    saved = out.with_name(f"{out.name}_saved")
    assert run_stage(name, *old, f"{name}.out_dir={saved}").returncode == 0
    old_set = _hashes(saved)
    assert old_set != new_set
    outcomes = set()
    for seconds in times:
        shutil.rmtree(out)
        shutil.copytree(saved, out)
        _killed(seconds, name, *new, f"{name}.out_dir={out}")
        found = _hashes(out)
        assert found in (old_set, new_set), (seconds, sorted(found))
        outcomes.add("new" if found == new_set else "old")
    assert "old" in outcomes  # the earliest kill lands before the set is complete


def test_a_killed_ingest_leaves_the_old_set_or_the_new(small_dataset, tmp_path):
    common = (f"ingest.graspxl_root={small_dataset / 'emb'}",)
    _check_kills("ingest", tmp_path / "tables", (*common, "ingest.test_fraction=0.9"), common,
                 (0.5, 2.5, 5.0))


def test_a_killed_render_leaves_the_old_set_or_the_new(small_dataset, tmp_path):
    common = (f"render.tables_dir={small_dataset / 'tables'}", "render.object_views=2", "render.grasp_views=1",
              "render.hand_poses=1", "render.hand_views=1", "render.workers=1")
    _check_kills("render", tmp_path / "renders", (*common, "render.size=16"), (*common, "render.size=24"),
                 (1.0, 4.0, 7.0))
