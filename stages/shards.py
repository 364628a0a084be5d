"""Merge the shards of a per-object stage (render or fit_objects) into its out_dir's tables; the shards' files
stay where they are, and the merged tables point at them."""

from __future__ import annotations

import logging
import sys

from pipeline.core.cli import failure, run, stage_params
from pipeline.steps.shards import TABLES, merge_stage

log = logging.getLogger("grasplat.shards")


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    stage = argv[0] if argv else ""
    usage = f"usage: python -m stages.shards {{{'|'.join(TABLES)}}} [key=value ...]"
    if stage in ("-h", "--help"):
        print(f"{usage}\n\n{__doc__}\n`python -m stages.shards <stage> --help` lists the keys it reads.")
        return
    if stage not in TABLES:
        raise SystemExit(usage)
    params = stage_params("shards", __doc__, argv[1:], shared=(stage,))
    section, out = params["shards"], params[stage].out_dir
    try:
        counts = merge_stage(stage, section.dir / stage, section.count, out)
    except FileNotFoundError as exc:
        raise failure("shards", exc) from None
    log.info("shards %s: %d shards -> %s (%s)", stage, section.count, out,
             ", ".join(f"{name}: {n} rows" for name, n in counts.items()))


if __name__ == "__main__":
    run(main, "shards")
