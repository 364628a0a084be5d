"""`dvc repro 2>&1 | python -m pipeline.study.timing OUT.json`: pass DVC's output through unchanged (progress bars
included) and time each stage from its "Running stage" line to the next; prints the table and writes it (seconds
per stage and the total) to OUT.json when any stage ran."""

from __future__ import annotations

import json
import os
import re
import sys
import time
from pathlib import Path

from pipeline.core import atomic

STAGE = re.compile(r"Running stage '([^']+)'")


class StageClock:
    """Seconds per stage from the stream's "Running stage" lines; clock() gives the time."""

    def __init__(self, clock=time.monotonic) -> None:
        self.clock, self.start, self.times, self.current, self.tail = clock, clock(), {}, None, ""

    def feed(self, text: str) -> None:
        """Take a chunk of the stream (any split: lines may straddle chunks)."""
        lines = (self.tail + text).split("\n")
        self.tail = lines.pop()
        for line in lines:
            if m := STAGE.search(line):
                self._switch(m[1])

    def _switch(self, stage: str | None) -> None:
        now = self.clock()
        if self.current is not None:
            self.times[self.current] = self.times.get(self.current, 0.0) + now - self.since
        self.current, self.since = stage, now

    def finish(self) -> dict:
        """{"stages": {name: seconds}, "total_s": seconds since start}."""
        self.feed("\n")
        self._switch(None)
        return {"stages": {k: round(v, 1) for k, v in self.times.items()},
                "total_s": round(self.clock() - self.start, 1)}


def main(argv: list[str] | None = None) -> None:
    out = Path((argv if argv is not None else sys.argv[1:])[0])
    clock = StageClock()
    while chunk := os.read(0, 65536):
        os.write(1, chunk)
        clock.feed(chunk.decode("utf-8", "replace"))
    result = clock.finish()
    for name, seconds in result["stages"].items():
        print(f"stage time  {name:<28} {seconds / 60:6.1f} min")
    print(f"stage time  {'total':<28} {result['total_s'] / 60:6.1f} min")
    if result["stages"]:
        atomic.write_text(out, json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
