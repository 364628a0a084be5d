"""Merge the shards of a per-object stage (render or fit_objects) into its out_dir's tables; the shards' files
stay where they are, and the merged tables point at them."""

from __future__ import annotations

import logging
import sys

from pipeline.core.cli import open_stage, run
from pipeline.steps.shards import TABLES, merge_stage

log = logging.getLogger("grasplat.shards")


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    merged = argv[0] if argv else ""
    usage = f"usage: python -m stages.shards {{{'|'.join(TABLES)}}} [key=value ...]"
    if merged in ("-h", "--help"):
        print(f"{usage}\n\n{__doc__}\n`python -m stages.shards <stage> --help` lists the keys it reads.")
        return
    if merged not in TABLES:
        raise SystemExit(usage)
    stage = open_stage("shards", __doc__, argv[1:], shared=(merged,))
    section, out = stage.section, stage.params[merged].out_dir
    with stage.failing(FileNotFoundError):
        counts = merge_stage(merged, section.dir / merged, section.count, out)
    log.info("shards %s: %d shards -> %s (%s)", merged, section.count, out,
             ", ".join(f"{name}: {n} rows" for name, n in counts.items()))

if __name__ == "__main__":
    run(main, "shards")
