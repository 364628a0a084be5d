"""`python -m tools.stage_times OUT.json [--cwd DIR] -- dvc repro`: run the command, showing its output as it
comes (in a pseudo-terminal when this is a terminal, so progress bars draw), and time each stage from its
"Running stage" line to the next; prints the table and writes it (seconds per stage and the total) to OUT.json
when any stage ran. Exits with the command's status."""

from __future__ import annotations

import argparse
import json
import os
import pty
import re
import subprocess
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


def _echo(fd: int, clock: StageClock) -> bytes:
    data = os.read(fd, 65536)
    clock.feed(data.decode("utf-8", "replace"))
    return data


def run(cmd: list[str], cwd: Path, clock: StageClock) -> int:
    """Run cmd in cwd, its output (stdout and stderr) echoed to stdout and fed to clock; returns its exit code."""
    if sys.stdout.isatty():
        here = Path.cwd()
        os.chdir(cwd)
        try:
            return os.waitstatus_to_exitcode(pty.spawn(cmd, lambda fd: _echo(fd, clock)))
        finally:
            os.chdir(here)
    with subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT) as proc:
        while data := _echo(proc.stdout.fileno(), clock):
            os.write(1, data)
    return proc.returncode


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tools.stage_times", description=__doc__)
    parser.add_argument("out", type=Path, help="JSON file for the stage times")
    parser.add_argument("--cwd", type=Path, default=Path("."), help="folder to run the command in")
    parser.add_argument("cmd", nargs="+", help="the command, after --")
    args = parser.parse_args(argv)
    clock = StageClock()
    try:
        code = run(args.cmd, args.cwd, clock)
    except OSError as exc:
        raise SystemExit(f"tools.stage_times: cannot run {args.cmd[0]}: {exc}") from None
    result = clock.finish()
    for name, seconds in result["stages"].items():
        print(f"stage time  {name:<28} {seconds / 60:6.1f} min")
    print(f"stage time  {'total':<28} {result['total_s'] / 60:6.1f} min")
    if result["stages"]:
        atomic.write_text(args.out, json.dumps(result, indent=2) + "\n")
    raise SystemExit(code)


if __name__ == "__main__":
    main()
