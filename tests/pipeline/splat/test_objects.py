import numpy as np
import pytest

from pipeline.core import tables
from pipeline.core.meshes import load_object_mesh
from pipeline.objects.catalog import write_catalog
from pipeline.render.records import pack_views
from pipeline.render.renderer import OBJECT, Renderer, object_mesh
from pipeline.render.views import RenderSettings, render_object_views
from pipeline.splat import objects as fit_mod
from pipeline.splat.fit import FitDiverged
from pipeline.splat.objects import ObjectFitSettings
from pipeline.splat.ply import read_ply, write_ply
from pipeline.steps.fit_objects import fit_objects
from pipeline.steps.ingest import ingest

SETTINGS = ObjectFitSettings(gaussians=800, sh_degree=1, iterations=40)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, open_hand):
    root = tmp_path_factory.mktemp("fit")
    write_catalog(root, 2, seed=0, texture_size=16)
    objects = ingest(root, "original", None, "auto", open_hand, 0.005, 0.2, root).objects
    renderer = Renderer(32, 32, 40.0, supersample=2)
    rows = []
    try:
        for obj in objects.to_pylist()[:1]:
            mesh = load_object_mesh(obj, root)
            renderer.set_mesh(OBJECT, object_mesh(mesh, np.asarray(obj["base_color"])))
            rows += render_object_views(renderer, obj["object_id"], np.asarray(mesh.vertices),
                                        RenderSettings(size=32, object_views=8, heldout_every=4))
    finally:
        renderer.close()
    return root, objects, pack_views(rows, root / "images.parquet", root)


def test_fits_write_plys_sheets_and_the_table(rendered, tmp_path):
    root, objects, views = rendered
    splats, rejects = fit_objects(objects, views, SETTINGS, tmp_path, root)
    first, second = objects.column("object_id").to_pylist()
    assert splats.column("object_id").to_pylist() == [first]
    assert rejects.to_pylist()[0]["item"] == second and "no object views" in rejects.to_pylist()[0]["reason"]
    row = splats.to_pylist()[0]
    assert row["heldout_views"] == 2 and row["train_views"] == 6 and row["attempts"] == 1
    assert row["psnr"] > 15 and row["gaussians"] > 0 and row["backend"] == "cpu"
    ply = tmp_path / "objects" / f"{first}.ply"
    assert len(read_ply(ply).means) == row["gaussians"]
    write_ply(read_ply(ply), tmp_path / "again.ply")
    assert (tmp_path / "again.ply").read_bytes() == ply.read_bytes()
    assert (tmp_path / "side_by_side" / f"{first}.png").stat().st_size > 0


def test_the_same_inputs_give_the_same_bytes(rendered, tmp_path):
    root, objects, views = rendered
    runs = []
    for _ in range(2):
        splats, _ = fit_objects(objects, views, SETTINGS, tmp_path, root)
        tables.write_table(splats, tmp_path / "splats.parquet")
        ply = tmp_path / "objects" / f"{splats.column('object_id')[0]}.ply"
        runs.append(((tmp_path / "splats.parquet").read_bytes(), ply.read_bytes()))
    assert not {"seconds", "cpu_seconds"} & set(splats.column_names)  # run times are logged, not stored
    assert runs[0] == runs[1]


def test_a_divergence_is_retried_once_then_rejected(rendered, tmp_path, monkeypatch):
    root, objects, views = rendered
    real, calls = fit_mod.fit, []

    def flaky(model, views_, s, scale):
        calls.append(s.lr_scale)
        if len(calls) == 1:
            raise FitDiverged("loss is nan at step 3")
        return real(model, views_, s, scale)

    monkeypatch.setattr(fit_mod, "fit", flaky)
    splats, _ = fit_objects(objects, views, SETTINGS, tmp_path, root)
    assert splats.column("attempts").to_pylist() == [2] and calls == [1.0, 1.0 / 3]

    def broken(*args):
        raise FitDiverged("loss is inf at step 0")

    monkeypatch.setattr(fit_mod, "fit", broken)
    splats, rejects = fit_objects(objects, views, SETTINGS, tmp_path / "b", root)
    assert splats.num_rows == 0
    assert "cannot fit 3DGS: diverged twice (last: loss is inf at step 0)" in rejects.column("reason").to_pylist()


def test_an_object_without_held_out_views_is_fitted_without_a_score(rendered, tmp_path):
    root, objects, views = rendered
    rows = [dict(r, split="train") for r in views.to_pylist()]
    all_train = tables.build_table(tables.VIEWS, tables.rows_to_columns(tables.VIEWS, rows))
    splats, _ = fit_objects(objects, all_train, SETTINGS, tmp_path, root)
    row = splats.to_pylist()[0]
    assert row["heldout_views"] == 0 and np.isnan(row["psnr"]) and row["train_views"] == 8
    assert (tmp_path / "objects" / f"{row['object_id']}.ply").is_file()


def test_objects_outside_the_wanted_splits_are_skipped_not_rejected(rendered, tmp_path):
    root, objects, views = rendered
    first_split = objects.column("split").to_pylist()[0]
    others = tuple(s for s in ("train", "val", "test", "zeroshot") if s != first_split)
    splats, rejects = fit_objects(objects, views, SETTINGS, tmp_path, root, splits=others)
    assert splats.num_rows == 0
    assert objects.column("object_id")[0].as_py() not in rejects.column("item").to_pylist()
    assert not (tmp_path / "objects").exists()
