"""How the benchmarks time a measurement against its baseline: a warm-up call of each, then rounds that call each
in turn, so that the machine's drift falls on all of them alike; the median of each, and the machine's load."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

ROUNDS = 5


def medians(cases: dict[str, Callable[[], object]], rounds: int = ROUNDS) -> dict[str, float]:
    """The median seconds per call of each case over rounds that call every case once in turn, after a warm-up
    call of each."""
    for fn in cases.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(rounds):
        for name, fn in cases.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(seconds) for name, seconds in times.items()}


def load_line(rounds: int = ROUNDS) -> str:
    """What the figures below were measured under: the load average, the CPUs and the rounds."""
    one, five, _ = os.getloadavg()
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return (f"load average {one:.2f} (5 min {five:.2f}) on {cpus} CPUs; medians of {rounds} alternating rounds "
            "after a warm-up")
