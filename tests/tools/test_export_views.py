import pytest

from pipeline.core import tables
from pipeline.core.views import read_pngs
from pipeline.render.views import RenderSettings
from pipeline.steps.render import render_dataset
from tools.export_views import export_pngs, main, safe_name

SETTINGS = RenderSettings(size=32, object_views=4, heldout_every=4, grasp_views=2, input_views=2, hand_poses=2,
                          hand_views=2)


@pytest.fixture(scope="module")
def rendered(one_object_dataset, open_hand, tmp_path_factory):
    root, t = one_object_dataset
    out = tmp_path_factory.mktemp("renders")
    views, _, _ = render_dataset(t.objects, t.grasps, t.sequences, open_hand, SETTINGS, out, root)
    tables.write_table(views, out / "views.parquet")
    return root, out, views.to_pylist()


def test_the_export_writes_the_stored_pngs_under_their_names(rendered, tmp_path):
    root, _, rows = rendered
    assert export_pngs(rows, root, tmp_path, progress=False) == 3 * len(rows)
    grasp = next(r for r in rows if r["kind"] == "grasp")
    loose = tmp_path / grasp["object_id"] / f"{grasp['view_id']}_rgb.png"
    assert loose.read_bytes() == read_pngs([grasp], root)[0]
    assert len(list((tmp_path / "hand").glob("*_depth.png"))) == sum(r["kind"] == "hand" for r in rows)


def test_the_command_exports_a_selection(rendered, tmp_path, monkeypatch, capsys):
    root, out, rows = rendered
    monkeypatch.chdir(root)
    main([str(tmp_path), "--views", str(out / "views.parquet"), "--kind", "object", "--column", "image"])
    objects = [r for r in rows if r["kind"] == "object"]
    assert sorted(p.name for p in tmp_path.rglob("*.png")) == sorted(f"{r['view_id']}_rgb.png" for r in objects)
    assert f"{len(objects)} PNG files of {len(objects)} views" in capsys.readouterr().out


def test_a_missing_views_table_exits_naming_it(tmp_path):
    with pytest.raises(SystemExit, match="export failed: .*nope.parquet"):
        main([str(tmp_path / "out"), "--views", str(tmp_path / "nope.parquet")])


@pytest.mark.parametrize("name", ["/etc/x.png", "../x.png", "a/../../x.png", "", "a\\\\..\\\\x.png"])
def test_names_that_leave_the_folder_are_refused(name):
    with pytest.raises(ValueError, match="unsafe image name"):
        safe_name(name)
