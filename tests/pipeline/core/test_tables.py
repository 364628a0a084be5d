import numpy as np
import pyarrow as pa
import pytest

from pipeline.core import tables

ALL = [tables.OBJECTS, tables.SEQUENCES, tables.GRASPS, tables.REJECTS]


@pytest.mark.parametrize("schema", ALL, ids=lambda s: s.metadata[b"table"].decode())
def test_every_field_is_documented_and_versioned(schema):
    assert schema.metadata[b"schema_version"] == tables.SCHEMA_VERSION.encode()
    for field in schema:
        assert field.metadata and field.metadata[b"doc"], field.name
        if pa.types.is_list(field.type) or pa.types.is_large_list(field.type):
            pytest.fail(f"{field.name} must be a fixed-size list")
        if pa.types.is_fixed_size_list(field.type):
            assert field.type.value_type == pa.float32()
    sort_keys = schema.metadata[b"sort_by"].decode().split(",")
    assert set(sort_keys) <= set(schema.names)


def test_lengths_carry_units():
    for schema in ALL:
        for field in schema:
            if field.name in {"extents", "hand_trans", "object_trans", "wrist", "lift_height", "center_offset"}:
                assert field.metadata[b"unit"] == b"m"


def test_build_table_sorts_and_checks_columns(tmp_path):
    cols = {"stage": ["s", "s"], "kind": ["object", "object"], "item": ["b", "a"], "file": ["f", "f"],
            "reason": ["r2", "r1"]}
    t = tables.build_table(tables.REJECTS, cols)
    assert t.column("item").to_pylist() == ["a", "b"]
    with pytest.raises(KeyError, match="columns do not match"):
        tables.build_table(tables.REJECTS, {k: v for k, v in cols.items() if k != "reason"})
    tables.write_table(tables.with_metadata(t, {"note": {"x": 1}}), tmp_path / "r.parquet")
    back = tables.read_table(tmp_path / "r.parquet")
    assert back.schema.metadata[b"note"] == b'{"x": 1}'
    assert back.schema.field("reason").metadata[b"doc"]


def test_fixed_list_is_row_major():
    arr = tables.fixed_list(np.arange(6).reshape(2, 3))
    assert arr.type == tables.vec(3) and arr.to_pylist() == [[0, 1, 2], [3, 4, 5]]


def _objects(ids: list[str]) -> pa.Table:
    n = len(ids)
    columns = {f.name: [None] * n for f in tables.OBJECTS}
    columns.update(object_id=ids, source=["embedded"] * n, size_class=["large"] * n, split=["train"] * n,
                   mesh_path=["m.obj"] * n, scale_to_m=[1.0] * n, center_offset=np.zeros((n, 3)),
                   extents=np.ones((n, 3)), num_vertices=[3] * n, num_faces=[1] * n, watertight=[False] * n,
                   textured=[False] * n, base_color=np.zeros((n, 3)), mesh_sha256=["0"] * n)
    return tables.build_table(tables.OBJECTS, columns)


@pytest.mark.parametrize("ids, fragment", [(["ok", "../../../../outside/x"], "is not a safe name"),
                                           (["a/b"], "is not a safe name"), (["box", "box"], "more than once")])
def test_unsafe_ids_and_repeated_keys_are_refused_when_read(tmp_path, ids, fragment):
    path = tmp_path / "objects.parquet"
    tables.write_table(_objects(ids), path)
    with pytest.raises(tables.TableError, match=f"^{path}: .*{fragment}"):
        tables.read_table(path)
    tables.write_table(_objects(["box", "mug"]), path)
    assert tables.read_table(path).num_rows == 2
