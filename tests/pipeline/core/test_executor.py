import os
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import pytest

from pipeline.core import executor
from tests.conftest import ROOT
from tests.pipeline.core.sleepy import note_start_and_nap


def _square(x: int) -> int:
    return x * x


def test_results_keep_the_items_order_in_process_and_in_worker_processes():
    assert executor.map_ordered(_square, range(5)) == [0, 1, 4, 9, 16]
    assert executor.map_ordered(_square, range(5), workers=2) == [0, 1, 4, 9, 16]


class Counter:
    """A worker context that counts the items of its process and notes when it is closed."""

    closed: list[str] = []

    def __init__(self, tag: str) -> None:
        self.tag, self.seen = tag, 0

    def close(self) -> None:
        Counter.closed.append(self.tag)


def _count(counter: Counter, item: int) -> tuple[int, int, int]:
    counter.seen += 1
    return os.getpid(), id(counter), counter.seen


def test_each_process_builds_the_context_once_and_an_in_process_run_closes_it():
    rows = executor.map_ordered(_count, range(8), workers=2, context=partial(Counter, "workers"))
    contexts: dict[int, set[int]] = {}
    for pid, context, _ in rows:
        contexts.setdefault(pid, set()).add(context)
    assert os.getpid() not in contexts and all(len(c) == 1 for c in contexts.values())
    assert sorted(seen for _, _, seen in rows) == sorted(k for pid in contexts for k in
                                                         range(1, 1 + sum(r[0] == pid for r in rows)))
    Counter.closed.clear()
    rows = executor.map_ordered(_count, range(3), context=partial(Counter, "here"))
    assert [seen for _, _, seen in rows] == [1, 2, 3] and Counter.closed == ["here"]


def test_costliest_items_start_first_and_results_keep_the_items_order(tmp_path):
    assert executor.start_order(["a", "bbb", "cc"], len) == [1, 2, 0]
    assert executor.start_order(["a", "bb", "cc"], None) == [0, 1, 2]
    assert executor.start_order(["aa", "b", "cc"], len) == [0, 2, 1]  # ties keep the items' order
    log = tmp_path / "starts.txt"
    items = [(str(log), name) for name in ("a", "bb", "ccc")]
    assert executor.map_ordered(note_start_and_nap, items, workers=2, cost=lambda item: len(item[1])) == \
        ["a", "bb", "ccc"]
    starts = log.read_text().split()
    assert set(starts[:2]) == {"ccc", "bb"} and starts[2] == "a"  # two workers: "a" waits for one of them


def test_an_address_or_the_backend_selects_ray_and_a_bad_backend_is_refused(monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert not executor.Compute().uses_ray()
    assert executor.Compute(backend="ray").uses_ray() and executor.Compute(ray_address="10.0.0.1:6379").uses_ray()
    monkeypatch.setenv("RAY_ADDRESS", "auto")
    assert executor.Compute().uses_ray()
    with pytest.raises(ValueError, match="local or ray"):
        executor.configure(executor.Compute(backend="slurm"))


def test_workers_die_within_seconds_of_a_killed_parent(tmp_path):
    script = ("import sys\nfrom pipeline.core.executor import map_ordered\n"
              "from tests.pipeline.core.sleepy import write_pid_and_sleep\n"
              "map_ordered(write_pid_and_sleep, [sys.argv[1]] * 2, workers=2)\n")
    parent = subprocess.Popen([sys.executable, "-c", script, str(tmp_path)], cwd=ROOT)
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
    assert len(workers) == 2
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 5
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"
