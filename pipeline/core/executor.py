"""The seam through which per-object work fans out: in-process, local worker processes, or Ray.

Local workers start with `spawn` (no inherited GL or torch state) and one llvmpipe/BLAS thread each, so
two workers on two cores roughly double throughput. With the Ray backend every item is one Ray task: on a
local Ray instance (no address given) or on the cluster at `compute.ray_address` / $RAY_ADDRESS. Tasks return
their results to the driver and write their files by path, so on a cluster the project folder must be on
storage every node mounts at the same path. Where the work uses a GPU, each task asks for
`compute.gpus_per_task`.
"""

from __future__ import annotations

import ctypes
import logging
import os
import pickle
import signal
import sys
import uuid
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any, Literal

from pipeline.core.progress import Progress, configure_logging

_SINGLE_THREAD = {"LP_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
_PR_SET_PDEATHSIG = 1  # prctl option: the signal a process gets when its parent dies
_CONTEXTS: dict[str, Any] = {}  # in a worker process: each map's context, by the map's token
_NO_CONTEXT = object()  # what _CONTEXTS holds for a map without one


@dataclass(frozen=True)
class Compute:
    """Where map_ordered runs work: params.yaml's `compute` block, which no stage depends on in DVC."""

    backend: Literal["local", "ray"] = "local"  # local (worker processes, each stage's `workers`) | ray
    ray_address: str = ""  # a Ray cluster; empty: $RAY_ADDRESS, else a local Ray instance
    gpus_per_task: float = 0.0  # GPUs per Ray task of work that uses one

    def uses_ray(self) -> bool:
        return self.backend == "ray" or bool(self.ray_address or os.environ.get("RAY_ADDRESS"))


_COMPUTE = [Compute()]


def configure(compute: Compute) -> None:
    """Set the backend every later map_ordered call in this process uses."""
    if compute.backend not in ("local", "ray"):
        raise ValueError(f"compute.backend is local or ray, not {compute.backend!r}")
    _COMPUTE[0] = compute


def _die_with_parent(parent: int) -> None:
    """Have Linux kill this worker when its parent dies, kill -9 included (elsewhere, nothing is asked)."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if parent and os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def _start_worker(token: str, context: Callable[[], Any] | None, parent: int = 0, level: int = logging.INFO) -> None:
    """A worker process's set-up: it dies with its parent, runs one thread, logs as the parent does and builds the
    map's context once."""
    _die_with_parent(parent)
    os.environ.update(_SINGLE_THREAD)
    configure_logging(level)  # a worker's log lines reach the parent's stderr, as the parent's do
    _CONTEXTS[token] = context() if context is not None else _NO_CONTEXT


def _apply(fn: Callable, token: str, item: Any) -> Any:
    """fn on item in a worker process: fn(item), or fn(context, item) where the map has a context."""
    context = _CONTEXTS[token]
    return fn(item) if context is _NO_CONTEXT else fn(context, item)


def map_ordered(fn: Callable[..., Any], items: Iterable[Any], workers: int = 1,
                context: Callable[[], Any] | None = None, desc: str | None = None, gpu: bool = False,
                cost: Callable[[Any], float] | None = None) -> list[Any]:
    """fn applied to every item, results in the items' order; workers > 1 uses local processes, the Ray
    backend one task per item (gpu: the work uses a GPU).

    With context (a picklable callable: a function, or functools.partial of one), every process that runs items
    builds context() once and calls fn(that context, item): what a process's items share (a renderer, a hand
    layer, settings); a context with a close() method is closed after an in-process run. With desc, progress
    named desc advances as results arrive (pipeline.core.progress: a bar on a terminal, log lines elsewhere).
    With cost (an estimate of an item's work, read in this process), workers start the costliest items first,
    so that a long item does not begin last and run alone at the end.
    """
    items = list(items)
    with Progress(len(items), desc) as progress:
        if _COMPUTE[0].uses_ray() and items:
            return _ray_map(fn, items, workers, context, progress, gpu, start_order(items, cost))
        if workers <= 1 or len(items) <= 1:
            return _in_process(fn, items, context, progress)
        level, token = logging.getLogger().getEffectiveLevel(), uuid.uuid4().hex
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"), initializer=_start_worker,
                                 initargs=(token, context, os.getpid(), level)) as pool:
            futures = {pool.submit(_apply, fn, token, items[k]): k for k in start_order(items, cost)}
            results: list[Any] = [None] * len(items)
            for future in as_completed(futures):
                results[futures[future]] = _advance(progress, future.result())
            return results


def _in_process(fn: Callable, items: list, context: Callable[[], Any] | None, progress: Progress) -> list:
    """fn on every item in this process, with the context built once (and closed after, when it can be)."""
    if context is None:
        return [_advance(progress, fn(item)) for item in items]
    shared = context()
    try:
        return [_advance(progress, fn(shared, item)) for item in items]
    finally:
        if hasattr(shared, "close"):
            shared.close()


def start_order(items: list, cost: Callable[[Any], float] | None) -> list[int]:
    """The items' positions in the order work on them starts: by decreasing cost, ties in item order."""
    if cost is None:
        return list(range(len(items)))
    costs = [cost(item) for item in items]
    return sorted(range(len(items)), key=lambda k: -costs[k])


def _advance(progress: Progress, result: Any) -> Any:
    progress.update()
    return result


def _ray_task(token: str, context: bytes, cwd: str, fn: Callable, item: bytes) -> bytes:
    """One item in a Ray worker, which builds the map's context at its first item. Everything crosses as pickles,
    as with worker processes: Ray's own zero-copy arrays are read-only."""
    if token not in _CONTEXTS:
        os.chdir(cwd)  # paths are relative to the driver's project folder
        _start_worker(token, pickle.loads(context))
    return pickle.dumps(_apply(fn, token, pickle.loads(item)))


def _ray_map(fn: Callable, items: list, workers: int, context: Callable[[], Any] | None, progress: Progress,
             gpu: bool, order: list[int]) -> list:
    import ray

    compute = _COMPUTE[0]
    if not ray.is_initialized():
        address = compute.ray_address or os.environ.get("RAY_ADDRESS") or None
        local = {} if address else {"num_cpus": max(1, workers), "include_dashboard": False}
        ray.init(address=address, log_to_driver=False, **local)
    task = ray.remote(_ray_task).options(num_cpus=1, num_gpus=compute.gpus_per_task if gpu else 0)
    shared = ray.put(pickle.dumps(context))
    token = uuid.uuid4().hex
    submitted = {k: task.remote(token, shared, os.getcwd(), fn, pickle.dumps(items[k])) for k in order}
    refs = [submitted[k] for k in range(len(items))]
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        progress.update(len(done))
    return [pickle.loads(ray.get(ref)) for ref in refs]
