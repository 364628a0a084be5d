"""The README's DuckDB and pandas examples run against real tables."""

import duckdb
import pandas as pd
import pytest

from pipeline.core import tables
from pipeline.steps.ingest import ingest
from tests.test_docs import blocks


@pytest.fixture(scope="module")
def table_dir(tmp_path_factory, graspxl_example, open_hand):
    root = tmp_path_factory.mktemp("browse")
    result = ingest(graspxl_example, "original", None, "auto", open_hand, 0.005, 0.2, graspxl_example)
    for name in ("objects", "sequences", "grasps", "rejects"):
        tables.write_table(getattr(result, name), root / "data" / "tables" / f"{name}.parquet")
    empty = tables.build_table(tables.PREDICTIONS, tables.rows_to_columns(tables.PREDICTIONS, []))
    tables.write_table(empty, root / "data" / "predictions" / "full.parquet")
    trials = tables.build_table(tables.TRIALS, tables.rows_to_columns(tables.TRIALS, []))
    tables.write_table(trials, root / "data" / "trials" / "trials.parquet")
    return root


def _readme_blocks(lang: str) -> list[str]:
    return [b.code for b in blocks() if b.document == "README.md" and b.lang == lang]


def test_readme_duckdb_queries_run(table_dir, monkeypatch):
    monkeypatch.chdir(table_dir)
    blocks = _readme_blocks("sql")
    assert blocks
    first = duckdb.sql(blocks[0]).df()
    assert len(first) == 6 and first["grasps"].sum() == 28
    for block in blocks[1:]:
        duckdb.sql(block).fetchall()


def test_readme_python_examples_run(table_dir, monkeypatch):
    monkeypatch.chdir(table_dir)
    scopes = []
    for code in _readme_blocks("python"):
        scopes.append({"pd": pd})
        exec(code, scopes[-1])
    assert len(scopes) == 2
    assert scopes[0]["out"].vertices.shape == (2, 778, 3)
    assert len(scopes[1]["grasps"]) == 28

