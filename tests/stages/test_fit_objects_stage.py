import pyarrow.parquet as pq

from pipeline.splat.ply import read_ply
from tests.stages.test_ingest_stage import run_stage


def test_fit_objects_runs_alone_with_overrides(small_dataset, tmp_path):
    tables, renders, out = small_dataset / "tables", tmp_path / "renders", tmp_path / "splats"
    steps = [("render", f"render.tables_dir={tables}", f"render.out_dir={renders}", "render.size=32",
              "render.object_views=8", "render.heldout_every=4", "render.grasp_views=1", "render.hand_poses=2",
              "render.hand_views=1"),
             ("fit_objects", f"fit_objects.tables_dir={tables}", f"fit_objects.renders_dir={renders}",
              f"fit_objects.out_dir={out}", "fit_objects.gaussians=500", "fit_objects.iterations=20",
              "fit_objects.only=[box_000]", "fit_objects.workers=1")]
    for name, *overrides in steps:
        res = run_stage(name, *overrides)
        assert res.returncode == 0, res.stderr
    splats = pq.read_table(out / "splats.parquet").to_pylist()
    assert [r["object_id"] for r in splats] == ["box_000"] and splats[0]["heldout_views"] == 2
    assert len(read_ply(tmp_path / splats[0]["ply_path"]).means) == splats[0]["gaussians"]
    assert pq.read_table(out / "rejects.parquet").num_rows == 0


def test_fit_objects_names_a_missing_input_table(tmp_path):
    res = run_stage("fit_objects", f"fit_objects.tables_dir={tmp_path}", f"fit_objects.renders_dir={tmp_path}")
    assert res.returncode != 0 and f"{tmp_path / 'objects.parquet'} does not exist" in res.stderr
