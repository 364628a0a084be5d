"""Every benchmark docs/performance.md lists runs at small sizes and prints its comparison (timings are not
checked)."""

import re
import subprocess
import sys

import pytest

from tests.conftest import ROOT
from tests.test_docs import blocks

SMALL = {  # the smallest arguments that still run every measured path of each benchmark
    "bench_hand_layer": ["--repeats", "1"],
    "bench_signed_distance": [],
    "bench_grasp_synthesis": ["--objects", "1", "--attempts", "1", "--retries", "0", "--steps", "40"],
    "bench_scan_synthesis": ["--attempts", "1", "--retries", "0", "--scan-like", "bottle_002", "--graspxl", "none"],
    "bench_render": ["--views", "4", "--size", "32"],
    "bench_rasterizer": ["--counts", "500", "--sizes", "32"],
    "bench_photometric_views": ["--views", "2", "--size", "32", "--rounds", "1"],
    "bench_projection": ["--counts", "500", "--repeats", "2"],
    "bench_fit_objects": ["--objects", "1", "--iterations", "20", "--baseline-steps", "2"],
    "bench_feature_cache": ["--images", "4", "--size", "56", "--epochs", "1", "--batch", "2"],
    "bench_dvc_noop": ["--stages", "3", "--repeats", "1"],
}
ON_THE_TINY_RUN = {"bench_trials", "bench_robot_trials"}  # read a run's tables: tests/test_pipeline_e2e.py runs
# them on the tiny run's


def listed() -> list[str]:
    """The benchmark modules docs/performance.md's benchmark block runs."""
    block = next(b for b in blocks() if b.document == "docs/performance.md" and "benchmarks.bench_" in b.code)
    return re.findall(r"python -m benchmarks\.(\w+)", block.code)


def test_every_listed_benchmark_is_run_here_or_on_the_tiny_run():
    assert sorted(listed()) == sorted(SMALL.keys() | ON_THE_TINY_RUN)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SMALL))
def test_benchmark_runs_small(name):
    out = subprocess.run([sys.executable, "-m", f"benchmarks.{name}", *SMALL[name]], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert re.search(r"\d+(\.\d+)?x\b|ratio", out.stdout), out.stdout  # the comparison it exists to print
