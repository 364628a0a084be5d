import io
import logging
import re
import subprocess
import sys
import time

from pipeline.core.progress import Progress, clock, track
from tests.conftest import ROOT


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_off_a_terminal_progress_logs_a_line_every_interval_and_one_at_the_end(caplog):
    caplog.set_level(logging.INFO, "grasplat.progress")
    with Progress(3, "fits", unit="object", interval=0.05, stream=io.StringIO()) as progress:
        for _ in range(3):
            time.sleep(0.12)
            progress.update()
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) >= 4 and lines[-1].startswith("fits: 3/3 objects (100%), ")
    assert any(re.fullmatch(r"fits: [12]/3 objects \(\d+%\), 0s, about 0s left", line) for line in lines), lines


def test_on_a_terminal_progress_is_a_bar_and_logs_nothing(caplog):
    caplog.set_level(logging.INFO, "grasplat.progress")
    stream = _Terminal()
    with Progress(2, "fits", interval=0.01, stream=stream) as progress:
        time.sleep(0.05)
        progress.update(2)
    assert not caplog.records and "fits: 100%" in stream.getvalue()


def test_without_a_name_progress_says_nothing(caplog):
    caplog.set_level(logging.INFO, "grasplat.progress")
    assert list(track([1, 2], None)) == [1, 2] and not caplog.records


def test_clock_reads_like_a_stopwatch():
    assert (clock(42.4), clock(187), clock(3720)) == ("42s", "3m07s", "1h02m")


def test_worker_processes_log_lines_and_progress_reach_the_parent_log():
    script = ("from pipeline.core.progress import configure_logging\nconfigure_logging()\n"
              "from pipeline.core import executor\n"
              "from tests.pipeline.core.sleepy import log_and_nap\n"
              "print(executor.map_ordered(log_and_nap, [0.6, 0.1, 0.1], workers=2, desc='naps'))\n")
    res = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[0.6, 0.1, 0.1]"
    assert len(re.findall(r"^\d\d:\d\d:\d\d INFO grasplat.worker: worker \d+ naps", res.stderr, re.M)) == 3
    assert re.search(r"^\d\d:\d\d:\d\d INFO grasplat.progress: naps: 3/3 items \(100%\)", res.stderr, re.M)
