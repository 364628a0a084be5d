"""The merge stages' work (render_merge, fit_objects_merge): a per-object stage's shard tables merged into its
out_dir; the shards' files stay where they are, and the merged tables point at them."""

from __future__ import annotations

from pathlib import Path

from pipeline.core import atomic, shards

TABLES = {"render": ["views.parquet", "rejects.parquet"], "fit_objects": ["splats.parquet", "rejects.parquet"]}
FIRST_SHARD_ONLY = {"render": ["hand_poses.parquet"], "fit_objects": []}  # the same in every shard


def merge_stage(stage: str, root: Path, count: int, out: Path) -> dict[str, int]:
    """The tables of stage's count shards under root/shard-<k> merged into out; returns the rows of each table.
    Raises FileNotFoundError naming a missing shard."""
    dirs = shards.shard_dirs(root, count)
    counts = shards.merge_files(dirs, TABLES[stage], out)
    for name in FIRST_SHARD_ONLY[stage]:
        atomic.write_bytes(out / name, (dirs[0] / name).read_bytes())
    return counts
