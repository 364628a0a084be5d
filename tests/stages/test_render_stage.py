import pyarrow.parquet as pq

from tests.stages.test_ingest_stage import run_stage


def test_render_runs_alone_with_overrides(tmp_path):
    emb, tables, out = tmp_path / "emb", tmp_path / "tables", tmp_path / "renders"
    steps = [("synthesize", f"synthesize.out_dir={emb}", f"synthesize.report_dir={tmp_path / 'rep'}",
              "synthesize.num_objects=2", "synthesize.attempts=1", "synthesize.texture_size=16",
              "synthesize.simulated_check=none"),
             ("ingest", f"ingest.graspxl_root={emb}", f"ingest.out_dir={tables}"),
             ("render", f"render.tables_dir={tables}", f"render.out_dir={out}", "render.size=3.2e1",
              "render.fov_deg=4e1",
              "render.object_views=2", "render.grasp_views=1", "render.only=[box_000]")]
    for name, *overrides in steps:
        res = run_stage(name, *overrides)
        assert res.returncode == 0, res.stderr
    views = pq.read_table(out / "views.parquet").to_pandas()
    assert set(views.object_id.dropna()) == {"box_000"} and (views.kind == "object").sum() == 2
    assert (views.kind == "input").sum() == (views.kind == "grasp").sum() >= 1
    assert set(views.width) == {32}  # 3.2e1, which YAML reads as a string, arrived as the integer 32
