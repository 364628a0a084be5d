"""docs/browse.md's DuckDB and pandas examples on the ingest tables, and the hand model page's layer example, run
against real tables (the GraspXL example)."""

import re

import duckdb
import pandas as pd
import pytest

from pipeline.core import tables
from pipeline.steps.ingest import ingest
from tests.test_docs import blocks

TABLES = {"data/tables/objects.parquet", "data/tables/sequences.parquet", "data/tables/grasps.parquet",
          "data/tables/rejects.parquet", "data/predictions/full.parquet", "data/trials/trials.parquet"}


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


def _blocks(document: str, lang: str) -> list[str]:
    """The document's blocks of lang that read only the tables this module's fixture writes."""
    mine = [b.code for b in blocks() if b.document == document and b.lang == lang]
    return [code for code in mine if "HandLayer(" in code or (paths := re.findall(r"data/[^'\"\s]+", code))
            and set(paths) <= TABLES]


def test_the_duckdb_queries_run(table_dir, monkeypatch):
    monkeypatch.chdir(table_dir)
    queries = _blocks("docs/browse.md", "sql")
    assert len(queries) == 5
    first = duckdb.sql(queries[0]).df()
    assert len(first) == 6 and first["grasps"].sum() == 28
    for query in queries[1:]:
        duckdb.sql(query).fetchall()


def test_the_python_examples_run(table_dir, monkeypatch):
    monkeypatch.chdir(table_dir)
    layer, *tables_ = _blocks("docs/design/hand-model.md", "python") + _blocks("docs/browse.md", "python")
    scope = {"pd": pd}
    exec(layer, scope)
    assert scope["out"].vertices.shape == (2, 778, 3)
    assert len(tables_) == 1
    scope = {"pd": pd}
    exec(tables_[0], scope)
    assert len(scope["grasps"]) == 28
