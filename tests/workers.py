"""How many pytest-xdist workers `bash setup.sh test` starts: the CPUs this process may use, at most one per
3 GiB of memory (xdist's own `-n auto` counts the host's cores, which a container's quota may not grant)."""

from __future__ import annotations

import os
from pathlib import Path

GIB = 1 << 30


def worker_count(cpus: int, cpu_max: str | None, memory: int, per_worker: int = 3 * GIB) -> int:
    """Workers for cpus usable CPUs, a cgroup v2 cpu.max line ("max 100000", "200000 100000") and memory bytes."""
    fields = (cpu_max or "").split()
    if len(fields) == 2 and fields[0].isdigit() and fields[1].isdigit() and int(fields[1]):
        cpus = min(cpus, max(1, int(fields[0]) // int(fields[1])))
    return max(1, min(cpus, memory // per_worker))


def _read(path: str) -> str | None:
    try:
        return Path(path).read_text()
    except OSError:
        return None


def main() -> None:
    memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    limit = (_read("/sys/fs/cgroup/memory.max") or "").strip()
    memory = min(memory, int(limit)) if limit.isdigit() else memory
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1  # macOS
    print(worker_count(cpus, _read("/sys/fs/cgroup/cpu.max"), memory))


if __name__ == "__main__":
    main()
