import pyarrow.parquet as pq

from tests.stages.test_ingest_stage import run_stage


def test_render_runs_alone_with_overrides(small_dataset, tmp_path):
    tables, out = small_dataset / "tables", tmp_path / "renders"
    res = run_stage("render", f"render.tables_dir={tables}", f"render.out_dir={out}", "render.size=3.2e1",
                    "render.fov_deg=4e1", "render.object_views=2", "render.grasp_views=1", "render.only=[box_000]")
    assert res.returncode == 0, res.stderr
    views = pq.read_table(out / "views.parquet").to_pandas()
    assert set(views.object_id.dropna()) == {"box_000"} and (views.kind == "object").sum() == 2
    assert (views.kind == "input").sum() == (views.kind == "grasp").sum() >= 1
    assert set(views.width) == {32}  # 3.2e1, which YAML reads as a string, arrived as the integer 32


def test_render_refuses_a_tables_folder_whose_object_id_leaves_the_output(tmp_path):
    import pyarrow as pa

    from tests.pipeline.core.test_tables import _objects

    tables_dir, out = tmp_path / "tables", tmp_path / "renders"
    tables_dir.mkdir()
    evil = _objects(["../../outside/x"])
    pq.write_table(evil, tables_dir / "objects.parquet")
    for name in ("grasps", "sequences"):
        pq.write_table(pa.table({"object_id": pa.array([], pa.string())}), tables_dir / f"{name}.parquet")
    res = run_stage("render", f"render.tables_dir={tables_dir}", f"render.out_dir={out}")
    assert res.returncode != 0 and "objects.parquet: object_id '../../outside/x' is not a safe name" in res.stderr
    assert not (tmp_path / "outside").exists() and not out.exists()
