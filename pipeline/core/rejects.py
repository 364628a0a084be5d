"""The rejects every stage keeps (an item it could not use, the file, the reason) and how files are named in
tables."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa

from pipeline.core import tables


def display_path(path: Path, base: Path) -> str:
    """Path relative to base when inside it, else absolute; a link is named by its own path, not its target's."""
    path = Path(os.path.abspath(path))
    try:
        return path.relative_to(os.path.abspath(base)).as_posix()
    except ValueError:
        return path.as_posix()


@dataclass
class Rejects:
    """Collected (kind, item, file, reason) rows of one stage; each is also logged as one line."""

    stage: str
    rows: list = field(default_factory=list)

    def add(self, kind: str, item: str, file: Path | str, reason: str) -> None:
        logging.getLogger(f"grasplat.{self.stage}").warning("reject %s %s (%s): %s", kind, item, file, reason)
        self.rows.append((kind, item, str(file), reason))

    def table(self) -> pa.Table:
        cols = list(zip(*self.rows, strict=True)) if self.rows else [[], [], [], []]
        return tables.build_table(tables.REJECTS, {"stage": [self.stage] * len(self.rows), "kind": list(cols[0]),
                                                   "item": list(cols[1]), "file": list(cols[2]),
                                                   "reason": list(cols[3])})
