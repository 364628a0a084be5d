"""Merge the shards of a per-object stage (render or fit_objects) into its out_dir's tables; the shards' files
stay where they are, and the merged tables point at them."""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from pipeline import atomic, shards
from stages._cli import stage_params

log = logging.getLogger("grasplat.shards")
TABLES = {"render": ["views.parquet", "rejects.parquet"], "fit_objects": ["splats.parquet", "rejects.parquet"]}
FIRST_SHARD_ONLY = {"render": ["hand_poses.parquet"], "fit_objects": []}  # the same in every shard


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    stage = argv[0] if argv else ""
    if stage not in TABLES:
        raise SystemExit(f"usage: python -m stages.shards {{{'|'.join(TABLES)}}} [key=value ...]")
    params = stage_params("shards", __doc__, argv[1:], shared=(stage,))
    p, out = params["shards"], Path(params[stage]["out_dir"])
    try:
        dirs = shards.shard_dirs(Path(p["dir"]) / stage, int(p["count"]))
    except FileNotFoundError as exc:
        raise SystemExit(f"shards failed: missing {exc}") from None
    counts = shards.merge_files(dirs, TABLES[stage], out)
    for name in FIRST_SHARD_ONLY[stage]:
        atomic.write_bytes(out / name, (dirs[0] / name).read_bytes())
    log.info("shards %s: %d shards -> %s (%s)", stage, len(dirs), out,
             ", ".join(f"{name}: {n} rows" for name, n in counts.items()))


if __name__ == "__main__":
    main()
