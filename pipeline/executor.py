"""The seam through which per-object work fans out: in-process, or local worker processes.

Workers start with `spawn` (no inherited GL or torch state) and one llvmpipe/BLAS thread each, so
two workers on two cores roughly double throughput. A cluster backend can replace `map_ordered`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any

from tqdm import tqdm

_SINGLE_THREAD = {"LP_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _start_worker(initializer: Callable | None, initargs: tuple) -> None:
    os.environ.update(_SINGLE_THREAD)
    if initializer is not None:
        initializer(*initargs)


def map_ordered(fn: Callable[[Any], Any], items: Iterable[Any], workers: int = 1,
                initializer: Callable | None = None, initargs: tuple = (), desc: str | None = None) -> list[Any]:
    """fn applied to every item, results in the items' order; workers > 1 uses local processes.

    With desc, a progress bar named desc advances as results arrive.
    """
    items = list(items)
    bar = tqdm(total=len(items), desc=desc, unit="item", disable=None if desc else True)
    with bar:
        if workers <= 1 or len(items) <= 1:
            if initializer is not None:
                initializer(*initargs)
            return [_advance(bar, fn(item)) for item in items]
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"), initializer=_start_worker,
                                 initargs=(initializer, initargs)) as pool:
            return [_advance(bar, result) for result in pool.map(fn, items)]


def _advance(bar: tqdm, result: Any) -> Any:
    bar.update(1)
    return result
