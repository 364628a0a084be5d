import hashlib
from pathlib import Path

import datasets
import numpy as np
import pyarrow as pa

from pipeline.core import camera
from pipeline.core.rejects import display_path
from pipeline.core.views import decode_depth, decode_labels, decode_rgb, read_pngs
from pipeline.render.views import RenderSettings
from pipeline.steps.render import render_dataset

SETTINGS = RenderSettings(size=64, object_views=8, heldout_every=4, grasp_views=2, hand_poses=4, hand_views=2)


def _render(one_object_dataset, open_hand, out: Path, objects=None):
    root, t = one_object_dataset
    return render_dataset(objects if objects is not None else t.objects, t.grasps, t.sequences, open_hand, SETTINGS,
                          out, root)


def test_views_table_and_packed_images(one_object_dataset, open_hand, tmp_path):
    views, poses, rejects = _render(one_object_dataset, open_hand, tmp_path)
    root = one_object_dataset[0]
    assert rejects.num_rows == 0
    kinds = views.to_pandas().kind.value_counts().to_dict()
    assert kinds == {"object": 8, "input": 1, "input_aug": SETTINGS.input_views - 1, "grasp": 2, "hand": 8}
    inputs = views.to_pandas().query("kind in ('input', 'input_aug')")
    assert len({tuple(c) for c in inputs.camera_to_world}) == SETTINGS.input_views  # each from its own camera
    assert poses.column("source").to_pylist() == ["open", "grasp", "random", "random"]
    assert poses.column("split").to_pylist() == ["train", "train", "train", "test"]
    assert views.to_pandas().query("kind == 'object'").split.tolist().count("test") == 2
    rows = views.to_pylist()
    hand_view = next(r for r in rows if r["kind"] == "hand")
    assert set(np.unique(decode_labels(read_pngs([hand_view], root, "mask")[0]))) == {0, 2}
    rgb, = read_pngs(rows[:1], root)
    labels, = read_pngs(rows[:1], root, "mask")
    depth, = read_pngs(rows[:1], root, "depth")
    rgb, labels, depth = decode_rgb(rgb), decode_labels(labels), decode_depth(depth)
    assert rgb.shape == (64, 64, 3) and labels.shape == depth.shape == (64, 64)
    np.testing.assert_array_equal(labels == 0, depth == 0)
    grasp_view = next(r for r in rows if r["kind"] == "grasp")
    assert 2 in decode_labels(read_pngs([grasp_view], root, "mask")[0])  # the hand is there
    assert {r["images_file"] for r in rows} == {display_path(tmp_path / "images.parquet", root)}
    assert not list(tmp_path.rglob("*_rgb.png"))  # one Parquet file, not a file per image


def test_the_images_load_with_hugging_face_datasets(one_object_dataset, open_hand, tmp_path):
    views, _, _ = _render(one_object_dataset, open_hand, tmp_path)
    loaded = datasets.load_dataset("parquet", data_files=str(tmp_path / "images.parquet"), split="train",
                                   cache_dir=str(tmp_path / "hf_cache"))
    assert loaded.num_rows == views.num_rows
    assert all(isinstance(loaded.features[c], datasets.Image) for c in ("image", "depth", "mask"))
    first = loaded[0]
    row = next(r for r in views.to_pylist() if r["view_id"] == first["view_id"])
    np.testing.assert_array_equal(np.asarray(first["image"]), decode_rgb(read_pngs([row], one_object_dataset[0])[0]))
    assert first["depth"].mode == "I;16" and first["image"].size == (64, 64)


def test_hand_starts_in_the_bottom_right_quadrant_of_the_input_image(one_object_dataset, open_hand, tmp_path):
    views, _, _ = _render(one_object_dataset, open_hand, tmp_path)
    grasps = one_object_dataset[1].grasps.to_pylist()
    seqs = one_object_dataset[1].sequences.to_pandas()
    for view in views.to_pandas().query("kind == 'input'").itertuples():
        first = seqs[(seqs.sequence_id == view.grasp_id) & (seqs.frame == 0)].iloc[0]
        wrist = np.asarray(first.hand_trans) + open_hand.rest_joints()[0] - np.asarray(first.object_trans)
        c2w = np.asarray(view.camera_to_world).reshape(4, 4)
        (x, y), = camera.project(wrist[None], c2w, 64, 64, SETTINGS.fov_deg)
        assert x > 32 and y > 32, (x, y)
    assert grasps


def test_same_params_give_same_bytes(one_object_dataset, open_hand, tmp_path):
    digests = []
    for run in ("a", "b"):
        _render(one_object_dataset, open_hand, tmp_path / run)
        digests.append({p.relative_to(tmp_path / run).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
                        for p in sorted((tmp_path / run).rglob("*")) if p.is_file()})
    assert digests[0] == digests[1] and set(digests[0]) == {"images.parquet", "sheets/box_000.png"}


def test_a_broken_mesh_lands_in_rejects(one_object_dataset, open_hand, tmp_path):
    root, t = one_object_dataset
    broken = root / "object_dataset" / "large" / "broken" / "broken.obj"
    broken.parent.mkdir(parents=True, exist_ok=True)
    broken.write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    row = {**t.objects.to_pylist()[0], "object_id": "broken", "mesh_path": broken.relative_to(root).as_posix()}
    objects = pa.concat_tables([t.objects, pa.Table.from_pylist([row], schema=t.objects.schema)])
    views, _, rejects = _render(one_object_dataset, open_hand, tmp_path, objects)
    assert rejects.to_pylist()[0]["item"] == "broken" and "NaN" in rejects.to_pylist()[0]["reason"]
    assert views.num_rows == 14 + 8  # the good object and the hand still rendered


def test_a_grasp_of_an_object_the_objects_table_lacks_is_a_reject(one_object_dataset, open_hand, tmp_path):
    root, t = one_object_dataset
    views, _, rejects = _render(one_object_dataset, open_hand, tmp_path, t.objects.slice(0, 0))
    rows = rejects.to_pylist()
    assert [r["kind"] for r in rows] == ["grasp"] * t.grasps.num_rows
    assert f"its object {t.grasps['object_id'][0].as_py()!r} is not in the objects table" in rows[0]["reason"]
    assert set(views.column("kind").to_pylist()) == {"hand"}


def test_worker_processes_give_the_same_views(one_object_dataset, open_hand, tmp_path):
    root, t = one_object_dataset
    copy = {**t.objects.to_pylist()[0], "object_id": "box_copy"}
    objects = pa.concat_tables([t.objects, pa.Table.from_pylist([copy], schema=t.objects.schema)])
    one = render_dataset(objects, t.grasps, t.sequences, open_hand, SETTINGS, tmp_path / "one", root)[0]
    two = render_dataset(objects, t.grasps, t.sequences, open_hand, SETTINGS, tmp_path / "two", root, workers=2)[0]
    assert set(one.column("object_id").to_pylist()) == {None, "box_000", "box_copy"}
    assert one.column("view_id").to_pylist() == two.column("view_id").to_pylist()
    assert (tmp_path / "one" / "images.parquet").read_bytes() == (tmp_path / "two" / "images.parquet").read_bytes()
    for a, b in zip(sorted((tmp_path / "one").rglob("*.png")), sorted((tmp_path / "two").rglob("*.png")), strict=True):
        assert a.read_bytes() == b.read_bytes()


def test_any_failure_while_rendering_one_object_is_that_objects_reject(one_object_dataset, open_hand, tmp_path,
                                                                        monkeypatch):
    from pipeline.steps import render as step

    def fails(*args, **kwargs):
        raise RuntimeError("the GL context was lost\nsecond line")

    monkeypatch.setattr(step, "render_object_views", fails)
    views, _, rejects = _render(one_object_dataset, open_hand, tmp_path)
    object_id = one_object_dataset[1].objects.column("object_id")[0].as_py()
    assert rejects.to_pylist()[0]["item"] == object_id
    assert rejects.to_pylist()[0]["reason"] == "cannot render: the GL context was lost"
    assert set(views.column("kind").to_pylist()) == {"hand"}  # the hand's views are kept
