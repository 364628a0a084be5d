import shutil

from tests.conftest import ROOT
from tests.stages.test_ingest_stage import run_stage


def _files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_render_on_a_local_ray_instance_writes_the_same_bytes_as_worker_processes(small_dataset, tmp_path):
    local, ray = tmp_path / "local", tmp_path / "ray"
    for folder in (local, ray):
        folder.mkdir()
        shutil.copy(ROOT / "params.yaml", folder / "params.yaml")
    small = [f"render.tables_dir={small_dataset / 'tables'}", "render.size=24", "render.object_views=3",
             "render.grasp_views=1", "render.input_views=1", "render.hand_poses=2", "render.hand_views=1",
             "render.workers=2"]
    res = run_stage("render", *small, cwd=local)
    assert res.returncode == 0, res.stderr
    res = run_stage("render", *small, "compute.backend=ray", cwd=ray)
    assert res.returncode == 0, res.stderr
    assert "Started a local Ray instance" in res.stderr
    produced = _files(local / "data" / "renders")
    assert {"images.parquet", "views.parquet", "sheets/box_000.png"} <= set(produced)
    assert produced == _files(ray / "data" / "renders")
