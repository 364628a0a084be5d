"""The worker count `bash setup.sh test` gives pytest-xdist (tests/workers.py)."""

import subprocess
import sys

import pytest

from tests.conftest import ROOT
from tests.workers import GIB, worker_count


@pytest.mark.parametrize(("cpus", "cpu_max", "memory", "expected"), [
    (2, None, 24 * GIB, 2),  # no cgroup file: the usable CPUs
    (64, "max 100000", 256 * GIB, 64),  # no quota
    (64, "200000 100000", 256 * GIB, 2),  # a container granted two CPUs on a 64-core host
    (64, "50000 100000", 256 * GIB, 1),  # half a CPU: one worker
    (16, None, 8 * GIB, 2),  # memory for two
    (4, None, 1 * GIB, 1),  # never fewer than one
    (4, "garbage", 24 * GIB, 4),  # an unreadable quota is ignored
])
def test_workers_follow_the_cpu_quota_and_memory(cpus, cpu_max, memory, expected):
    assert worker_count(cpus, cpu_max, memory) == expected


def test_the_command_prints_a_positive_count():
    out = subprocess.run([sys.executable, "-m", "tests.workers"], cwd=ROOT, capture_output=True, text=True,
                         check=True)
    assert int(out.stdout) >= 1
