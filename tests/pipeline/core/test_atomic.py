import pytest

from pipeline.core import atomic


def _set(folder, text: str) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("a.parquet", "b.parquet"):
        (folder / name).write_text(f"{text} {name}")


def test_a_finished_set_replaces_the_old_one_whole(tmp_path):
    final = tmp_path / "out"
    _set(final, "old")
    with atomic.output_set(final, {"a.parquet", "b.parquet"}) as staging:
        assert staging.parent == tmp_path and staging != final
        _set(staging, "new")
        assert (final / "a.parquet").read_text() == "old a.parquet"  # nothing new is visible before the end
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert [(final / n).read_text() for n in ("a.parquet", "b.parquet")] == ["new a.parquet", "new b.parquet"]


def test_a_failed_block_keeps_the_old_set_and_removes_the_new(tmp_path):
    final = tmp_path / "out"
    _set(final, "old")
    with pytest.raises(RuntimeError), atomic.output_set(final, {"a.parquet", "b.parquet"}) as staging:
        (staging / "a.parquet").write_text("half")
        raise RuntimeError("killed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert (final / "a.parquet").read_text() == "old a.parquet"


def test_a_first_run_creates_the_folder_and_leftovers_of_killed_runs_go(tmp_path):
    final = tmp_path / "out"
    (tmp_path / ".out.abc123.tmp").mkdir()
    with atomic.output_set(final, {"a.parquet"}) as staging:
        (staging / "a.parquet").write_text("x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_folder_holding_other_files_is_refused_before_any_work(tmp_path):
    final = tmp_path / "home"
    _set(final, "old")
    (final / "thesis.tex").write_text("years of work")
    with pytest.raises(ValueError, match="holds 'thesis.tex', which this stage does not write"):
        with atomic.output_set(final, {"a.parquet", "b.parquet"}):
            raise AssertionError("not reached")
    assert (final / "thesis.tex").read_text() == "years of work"
