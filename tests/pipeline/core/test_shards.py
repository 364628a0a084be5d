import pytest

from pipeline.core import shards, tables


def _rejects(items: list[str]):
    rows = [{"stage": "render", "kind": "object", "item": i, "file": f"{i}.obj", "reason": "r"} for i in items]
    return tables.build_table(tables.REJECTS, tables.rows_to_columns(tables.REJECTS, rows))


def test_shards_split_every_object_exactly_once_and_refuse_a_bad_index():
    ids = [f"obj_{k:03d}" for k in range(50)]
    parts = [shards.objects_of(ids, k, 4) for k in range(4)]
    assert sorted(sum(parts, [])) == ids and all(parts)
    assert shards.objects_of(ids, 0, 1) == ids
    with pytest.raises(ValueError, match="0 .. count-1"):
        shards.objects_of(ids, 4, 4)


def test_merged_tables_are_sorted_and_a_missing_shard_is_named(tmp_path):
    tables.write_table(_rejects(["c", "a"]), tmp_path / "shard-0" / "rejects.parquet")
    tables.write_table(_rejects(["b"]), tmp_path / "shard-1" / "rejects.parquet")
    counts = shards.merge_files(shards.shard_dirs(tmp_path, 2), ["rejects.parquet"], tmp_path / "out")
    merged = tables.read_table(tmp_path / "out" / "rejects.parquet")
    assert counts == {"rejects.parquet": 3} and merged.column("item").to_pylist() == ["a", "b", "c"]
    assert merged.schema.metadata == _rejects([]).schema.metadata
    with pytest.raises(FileNotFoundError, match="shard-2"):
        shards.shard_dirs(tmp_path, 3)


def test_a_stage_takes_its_shard_within_only_and_every_object_when_unsharded():
    ids = [f"obj_{k:03d}" for k in range(20)]
    assert shards.selection(ids, [], 0, 1) is None
    assert shards.selection(ids, ["obj_001"], 0, 1) == ["obj_001"]
    assert sorted(shards.selection(ids, [], 0, 2) + shards.selection(ids, [], 1, 2)) == ids
    with pytest.raises(ValueError, match="shard 2 of 2"):
        shards.selection(ids, [], 2, 2)


def test_only_naming_an_unknown_object_is_an_error():
    with pytest.raises(ValueError, match="only names 1 object ids that are not in the objects table: mug_9 "
                                         r"\(known: box_0, mug_1\)"):
        shards.selection(["box_0", "mug_1"], ["mug_9", "box_0"], 0, 1)
