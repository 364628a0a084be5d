import json
import sys

import pytest

from tools.stage_times import StageClock, main


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_each_stage_runs_until_the_next_starts_even_across_chunks():
    t = FakeClock()
    clock = StageClock(t)
    t.now = 1.0
    clock.feed("Running stage 'synthesize':\n> python -m stages.synthesize\nprogress 10%\r")
    t.now = 61.0
    clock.feed("progress 100%\nRunning st")
    clock.feed("age 'train@full':\n")
    t.now = 181.0
    clock.feed("Use `dvc push` to send your updates to remote storage.")
    t.now = 182.0
    assert clock.finish() == {"stages": {"synthesize": 60.0, "train@full": 121.0}, "total_s": 182.0}


def test_a_no_op_run_times_no_stage():
    clock = StageClock(FakeClock())
    clock.feed("Stage 'synthesize' didn't change, skipping\nData and pipelines are up to date.\n")
    assert clock.finish()["stages"] == {}


def test_the_command_runs_in_its_folder_and_its_status_and_stage_times_come_back(tmp_path, capfd):
    script = "import os; print(\"Running stage 'a':\", os.getcwd()); raise SystemExit(3)"
    out = tmp_path / "times.json"
    with pytest.raises(SystemExit) as exit_:
        main([str(out), "--cwd", str(tmp_path), "--", sys.executable, "-c", script])
    assert exit_.value.code == 3
    shown = capfd.readouterr().out
    assert f"Running stage 'a': {tmp_path}" in shown and "stage time  a" in shown
    assert set(json.loads(out.read_text())["stages"]) == {"a"}
