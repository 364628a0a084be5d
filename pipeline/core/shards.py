"""Shards of the per-object stages: which objects a shard takes (a stable hash of the id, so adding objects
moves few), and the shards' tables merged back into one."""

from __future__ import annotations

import errno
from pathlib import Path

import pyarrow as pa

from pipeline.core import ids, tables


def shard_of(object_id: str, count: int) -> int:
    """The shard (0 .. count-1) an object belongs to."""
    return ids.stable_hash(object_id) % count


def objects_of(object_ids: list[str], index: int, count: int) -> list[str]:
    """The ids of shard index of count, in their order; raises ValueError on a bad index or count."""
    if count < 1 or not 0 <= index < count:
        raise ValueError(f"shard {index} of {count}: the index must be 0 .. count-1 and the count at least 1")
    return [o for o in object_ids if shard_of(o, count) == index]


def selection(object_ids: list[str], only: list[str], shard: int, count: int, key: str = "only") -> list[str] | None:
    """The object ids a per-object stage works on: those of shard of count, within only when given; None (every
    object) for a single shard with no only. Raises ValueError on a bad shard or on ids in only (the param key)
    that are not objects."""
    unknown = sorted(set(only) - set(object_ids))
    if unknown:
        known = ", ".join(sorted(object_ids)[:5]) + (", ..." if len(object_ids) > 5 else "")
        raise ValueError(f"{key} names {len(unknown)} object ids that are not in the objects table: "
                         f"{', '.join(unknown[:5])} (known: {known or 'none'})")
    ids = objects_of([o for o in object_ids if not only or o in only], shard, count)
    return None if count == 1 and not only else ids


def shard_dirs(root: Path, count: int) -> list[Path]:
    """root/shard-<k> for every shard; raises FileNotFoundError naming the first one missing."""
    dirs = [Path(root) / f"shard-{k}" for k in range(count)]
    missing = [d for d in dirs if not d.is_dir()]
    if missing:
        raise FileNotFoundError(errno.ENOENT, "shard output missing (run every shard first)", str(missing[0]))
    return dirs


def merge(parts: list[pa.Table]) -> pa.Table:
    """One table from the shards' tables of one schema, sorted by the schema's sort keys."""
    return tables.sort_rows(pa.concat_tables(parts))


def merge_files(dirs: list[Path], names: list[str], out: Path) -> dict[str, int]:
    """Each named table merged from every shard folder into out; returns the rows of each."""
    counts = {}
    for name in names:
        merged = merge([tables.read_table(d / name) for d in dirs])
        tables.write_table(merged, Path(out) / name)
        counts[name] = merged.num_rows
    return counts
