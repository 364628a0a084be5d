"""Progress that reaches a log: a bar on a terminal; elsewhere (a `dvc repro` log, CI) timestamped lines at least
every HEARTBEAT_S seconds while work runs, so no stage goes silent; and the logging setup worker processes share
with their parent."""

from __future__ import annotations

import logging
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import Any, TextIO

from tqdm import tqdm

LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"  # timestamped: a dvc repro log shows the pace
LOG_DATE = "%H:%M:%S"
HEARTBEAT_S = 20.0

log = logging.getLogger("grasplat.progress")


def configure_logging(level: int = logging.INFO) -> None:
    """Every grasplat process's log format (stages and their workers alike), on stderr."""
    logging.basicConfig(level=level, format=LOG_FORMAT, datefmt=LOG_DATE)


class Progress:
    """Counts work done as `with Progress(total, desc) as p: ... p.update()`: a tqdm bar when stream is a terminal,
    else a log line from a background thread every interval seconds (and one at the end), with the count, the
    elapsed time and an estimate of what is left. Without desc it says nothing."""

    def __init__(self, total: int, desc: str | None, unit: str = "item", interval: float = HEARTBEAT_S,
                 stream: TextIO | None = None) -> None:
        self.total, self.desc, self.unit, self.interval, self.done = total, desc, unit, interval, 0
        stream = stream or sys.stderr
        self.terminal = bool(desc) and hasattr(stream, "isatty") and stream.isatty()
        self.bar = tqdm(total=total, desc=desc, unit=unit, file=stream) if self.terminal else None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True) if desc and not self.terminal else None
        self.start = time.monotonic()

    def __enter__(self) -> Progress:
        if self._thread is not None:
            self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            if exc[0] is None:
                log.info("%s", self.line())
        if self.bar is not None:
            self.bar.close()

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)

    def line(self) -> str:
        """'desc: 12/40 items (30%), 1m05s, about 2m32s left'."""
        elapsed = time.monotonic() - self.start
        share = self.done / self.total if self.total else 1.0
        left = f", about {clock(elapsed / share - elapsed)} left" if 0 < share < 1 else ""
        return f"{self.desc}: {self.done}/{self.total} {self.unit}s ({share:.0%}), {clock(elapsed)}{left}"

    def _beat(self) -> None:
        while not self._stop.wait(self.interval):
            log.info("%s", self.line())


def clock(seconds: float) -> str:
    """Seconds as '42s', '3m07s' or '1h02m'."""
    s = int(round(seconds))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{s % 3600 // 60:02d}m"


def track(items: Iterable, desc: str, total: int | None = None, unit: str = "item") -> Iterator:
    """The items, counted by a Progress named desc."""
    items = list(items) if total is None else items
    with Progress(len(items) if total is None else total, desc, unit) as progress:
        for item in items:
            yield item
            progress.update()
