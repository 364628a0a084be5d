import hashlib
import logging
import os
import shutil

import numpy as np
import pytest
import torch

from pipeline.core import tables
from pipeline.core.ids import split_for
from pipeline.hand import HandLayer
from pipeline.ingest.grasps import closed_frame, finger_flexion
from pipeline.steps.ingest import ingest
from tests.pipeline.ingest.corpus import (
    save_sequence,
    sequence_dict,
    true_extents,
    write_flat_mi_ycb,
    write_pybullet_ycb,
    write_ycb,
)


def _run(root, hand, base, **kw):
    args = dict(convention="original", ycb_root=None, ycb_units="auto", lift_threshold=0.005, test_fraction=0.2)
    args.update(kw)
    return ingest(root, args["convention"], args["ycb_root"], args["ycb_units"], hand, args["lift_threshold"],
                  args["test_fraction"], base)


@pytest.fixture(scope="module")
def fixture_result(graspxl_example, open_hand):
    return _run(graspxl_example, open_hand, graspxl_example)


def test_every_graspxl_example_sequence_ingests(fixture_result):
    r = fixture_result
    assert r.rejects.num_rows == 0
    assert r.objects.num_rows == 6 and r.grasps.num_rows == 28
    assert len(set(r.sequences.column("sequence_id").to_pylist())) == 28
    objects = r.objects.to_pandas()
    assert set(objects.source) == {"graspxl"} and not objects.textured.any()
    assert (objects.num_faces <= 3000).all() and ((objects.extents.map(max) > 0.05)).all()
    assert set(objects.split) <= {"train", "test"}


def test_every_fixture_grasp_frame_comes_after_the_fingers_have_closed(fixture_result, open_hand):
    seq, lifted = fixture_result.sequences.to_pandas(), []
    for g in fixture_result.grasps.to_pylist():
        rows = seq[seq.sequence_id == g["sequence_id"]].sort_values("frame")
        z = np.stack(rows.object_trans.to_numpy())[:, 2]
        pose = np.stack(rows.hand_pose.to_numpy()) + open_hand.hands_mean  # stored minus hands_mean
        flex, frame, closed = finger_flexion(pose), g["grasp_frame"], closed_frame(pose)
        assert frame >= closed and flex[frame] >= flex[0] + 0.75 * (flex.max() - flex[0]), g["sequence_id"]
        assert z[frame] >= z[closed] + 0.005 and (z[closed:frame] < z[closed] + 0.005).all(), g["sequence_id"]
        lifted.append(np.linalg.norm(pose[frame] - pose[-15]))  # against the hand 15 frames before the end, lifted
    # a rise from frame 0 chose frames whose pose was a median 0.91 rad from the lifted hand's; these 0.27
    assert len(lifted) == 28 and np.median(lifted) < 0.4


def test_object_frame_grasp_reproduces_the_world_hand(fixture_result, open_hand):
    """Posing the hand from object-frame params, then moving it by the object pose, gives the world hand."""
    from scipy.spatial.transform import Rotation

    layer = HandLayer(open_hand, dtype=torch.float64)
    g = fixture_result.grasps.to_pandas()

    def t(col):
        return torch.as_tensor(np.stack(g[col].to_numpy()), dtype=torch.float64)

    world = layer(t("world_hand_rot"), t("hand_pose"), None, t("world_hand_trans")).vertices
    local = layer(t("hand_rot"), t("hand_pose"), None, t("hand_trans")).vertices
    r_obj = torch.as_tensor(Rotation.from_rotvec(np.stack(g.world_object_rot)).as_matrix())
    moved = torch.einsum("bkl,bvl->bvk", r_obj, local) + t("world_object_trans")[:, None]
    assert (moved - world).abs().max() < 1e-5
    wrist = layer(t("hand_rot"), t("hand_pose"), None, t("hand_trans")).joints[:, 0]
    assert (wrist - t("wrist")).abs().max() < 1e-6


def test_the_fixture_grasps_carry_their_contact_and_auto_picks_original(graspxl_example, open_hand, caplog):
    caplog.set_level(logging.INFO, "grasplat.ingest")
    r = _run(graspxl_example, open_hand, graspxl_example, convention="auto")
    assert "ingest.graspxl_convention=auto chose original" in caplog.text
    assert r.grasps.schema.metadata[b"source_convention"] == b'"original"'
    assert r.grasps.schema.metadata[b"requested_convention"] == b'"auto"'
    g = r.grasps.to_pandas()
    tips = np.median(np.stack(g.tip_distance), axis=1)
    assert np.isfinite(g.max_penetration).all() and 0.002 < np.median(tips) < 0.03  # the open hand is not MANO
    assert "GraspXL sequences applied to the open hand asset, which is not MANO" in caplog.text
    assert f"a median {1000 * np.median(tips):.1f} mm from the surface" in caplog.text


def test_auto_picks_tabletop_for_tabletop_files_and_a_wrong_convention_warns(tmp_path, one_object_dataset, open_hand,
                                                                           caplog):
    root, original = one_object_dataset
    table = tmp_path / "tabletop"
    shutil.copytree(root / "object_dataset", table / "object_dataset")
    for path in sorted(root.glob("mano_dataset_*/*/*/mano_*.npy")):
        data = np.load(path, allow_pickle=True).item()  # this test's own synthesised file
        hand = data["right_hand"]
        data["right_hand"] = {**hand, "pose": (hand["pose"] + open_hand.hands_mean).astype(np.float32),
                              "trans": (hand["trans"] + open_hand.rest_joints()[0]).astype(np.float32)}
        (table / path.relative_to(root)).parent.mkdir(parents=True, exist_ok=True)
        np.save(table / path.relative_to(root), np.array(data, dtype=object), allow_pickle=True)
    caplog.set_level(logging.INFO, "grasplat.ingest")
    auto = _run(table, open_hand, tmp_path, convention="auto")
    assert "auto chose tabletop" in caplog.text and auto.grasps.schema.metadata[b"source_convention"] == b'"tabletop"'
    a, b = original.grasps.to_pandas(), auto.grasps.to_pandas()
    for col in ("hand_rot", "hand_pose", "hand_trans", "tip_distance"):
        np.testing.assert_allclose(np.stack(a[col]), np.stack(b[col]), atol=1e-5)
    assert np.median(np.stack(b.tip_distance)) < 0.01  # the synthesiser's grasps touch their object
    caplog.clear()
    _run(table, open_hand, tmp_path, convention="original")
    assert "under ingest.graspxl_convention=original and hand grasplat-open-hand: check both" in caplog.text


def test_tabletop_convention_reads_to_the_same_tables(tmp_path, open_hand):
    from pipeline.objects.catalog import write_catalog

    for name in ("orig", "table"):
        write_catalog(tmp_path / name, 1, seed=0, texture_size=16)
    data = sequence_dict("box_000")
    save_sequence(tmp_path / "orig", "box_000", 1, data)
    hand = data["right_hand"]
    table_data = {**data, "right_hand": {"rot": hand["rot"], "pose": hand["pose"] + open_hand.hands_mean.astype(
        np.float32), "trans": hand["trans"] + open_hand.rest_joints()[0].astype(np.float32)}}
    save_sequence(tmp_path / "table", "box_000", 0, table_data)
    a = _run(tmp_path / "orig", open_hand, tmp_path).grasps.to_pandas()
    b = _run(tmp_path / "table", open_hand, tmp_path, convention="tabletop").grasps.to_pandas()
    for col in ("hand_rot", "hand_pose", "hand_trans", "wrist"):
        np.testing.assert_allclose(np.stack(a[col]), np.stack(b[col]), atol=1e-5)
    assert b.attempt.tolist() == [0]


@pytest.mark.parametrize("scale,units,expected", [(100.0, "auto", 0.01), (1.0, "auto", 1.0), (1000.0, "auto", 0.001),
                                                  (100.0, "cm", 0.01)])
def test_ycb_layouts_units_and_recentring(tmp_path, open_hand, scale, units, expected):
    made = write_ycb(tmp_path / "ycb", units_scale=scale)
    r = _run(None, open_hand, tmp_path, ycb_root=tmp_path / "ycb", ycb_units=units)
    objects = r.objects.to_pandas().set_index("object_id")
    assert sorted(objects.index) == sorted(made) and r.rejects.num_rows == 0
    assert (objects.split == "zeroshot").all() and (objects.source == "ycb").all()
    np.testing.assert_allclose(objects.scale_to_m, expected)
    box = objects.loc["003_cracker_box"]
    assert box.mesh_path.endswith("003_cracker_box/google_16k/textured.obj") and box.textured
    assert box.texture_path.endswith("textured.png")
    assert 0.04 < max(box.extents) < 0.25
    np.testing.assert_allclose(box.center_offset, [0.02, -0.03, 0.05], atol=1e-6)


def test_ycb_units_are_guessed_per_file_with_a_warning_when_they_disagree(tmp_path, open_hand, caplog):
    write_ycb(tmp_path / "ycb", units_scale=1000.0)
    metres = write_ycb(tmp_path / "ycb_m", units_scale=1.0)["005_tomato_soup_can"]
    target = tmp_path / "ycb" / "005_tomato_soup_can" / "google_16k"
    for f in metres.parent.iterdir():
        (target / f.name).write_bytes(f.read_bytes())
    r = _run(None, open_hand, tmp_path, ycb_root=tmp_path / "ycb")
    objects = r.objects.to_pandas().set_index("object_id")
    np.testing.assert_allclose(objects.scale_to_m.loc[["003_cracker_box", "005_tomato_soup_can", "flat_mug"]],
                               [0.001, 1.0, 0.001])
    assert 0.04 < max(objects.loc["005_tomato_soup_can"].extents) < 0.25
    assert "1 of 3 are not in 0.001 m units (005_tomato_soup_can)" in caplog.text


def test_a_ycb_root_whose_meshes_all_fail_says_so_instead_of_naming_units(tmp_path, open_hand, caplog):
    (tmp_path / "ycb" / "001_broken" / "google_16k").mkdir(parents=True)
    (tmp_path / "ycb" / "001_broken" / "google_16k" / "textured.obj").write_text("not a mesh")
    r = _run(None, open_hand, tmp_path, ycb_root=tmp_path / "ycb")
    assert r.objects.num_rows == 0 and r.rejects.column("item").to_pylist() == ["001_broken"]
    assert "no mesh could be loaded (1 rejected)" in caplog.text and "YCB units" not in caplog.text


URDF = '<robot name="x"><link name="base"><visual><geometry><mesh filename="{mesh}" scale="{scale}"/></geometry>' \
       '</visual></link></robot>'


def test_a_urdf_scale_beside_a_ycb_mesh_sets_its_units(tmp_path, open_hand):
    made = write_ycb(tmp_path / "ycb", units_scale=1000.0)  # millimetre files, which the size alone reads as mm
    (made["003_cracker_box"].parent.parent / "model.urdf").write_text(URDF.format(mesh="google_16k/textured.obj",
                                                                                  scale="0.0001 0.0001 0.0001"))
    (made["flat_mug"].parent / "flat_mug.urdf").write_text(URDF.format(mesh="textured.obj", scale="abc"))
    # a URDF above flat_mug's folder naming another object's textured.obj does not scale flat_mug's
    (tmp_path / "ycb" / "box.urdf").write_text(URDF.format(mesh="003_cracker_box/google_16k/textured.obj",
                                                           scale="0.5"))
    os.mkfifo(made["005_tomato_soup_can"].parent / "fifo.urdf")  # passed over, never opened
    r = _run(None, open_hand, tmp_path, ycb_root=tmp_path / "ycb")
    scale = r.objects.to_pandas().set_index("object_id").scale_to_m
    # the URDF's scale wins over the size's guess; an unreadable scale leaves the guess
    np.testing.assert_allclose(scale.loc[["003_cracker_box", "005_tomato_soup_can", "flat_mug"]], [1e-4, 1e-3, 1e-3])


def test_three_ycb_layouts_in_mixed_units_ingest_at_their_true_size(tmp_path, open_hand, caplog):
    root = tmp_path / "ycb"
    write_ycb(root, units_scale=1.0)  # google_16k and flat textured.obj, metres
    write_flat_mi_ycb(root / "006_mustard_bottle", "bottle_002", 100.0)  # centimetres, MI_*_D.png texture
    write_pybullet_ycb(root / "YcbPottedMeatCan", "cylinder_001", 10.0, 0.1)  # decimetres, named by the URDF
    r = _run(None, open_hand, tmp_path, ycb_root=root)
    objects = r.objects.to_pandas().set_index("object_id")
    assert r.rejects.num_rows == 0 and objects.textured.all()
    truth = {"003_cracker_box": "box_000", "005_tomato_soup_can": "cylinder_001", "flat_mug": "mug_003",
             "006_mustard_bottle": "bottle_002", "YcbPottedMeatCan": "cylinder_001"}
    for object_id, template in truth.items():
        np.testing.assert_allclose(objects.loc[object_id].extents, true_extents(template), rtol=0.1)
    np.testing.assert_allclose(objects.scale_to_m.loc[["006_mustard_bottle", "YcbPottedMeatCan"]], [0.01, 0.1])
    assert objects.loc["006_mustard_bottle"].texture_path.endswith("MI_006_mustard_bottle_D.png")
    assert objects.loc["YcbPottedMeatCan"].mesh_path.endswith("textured_simple_reoriented.obj")
    assert "2 of 5 are not in 1 m units (006_mustard_bottle, YcbPottedMeatCan)" in caplog.text


def test_single_ycb_object_folder(tmp_path, open_hand):
    made = write_ycb(tmp_path / "ycb", units_scale=1.0)
    r = _run(None, open_hand, tmp_path, ycb_root=made["003_cracker_box"].parents[1])
    assert r.objects.column("object_id").to_pylist() == ["003_cracker_box"]


def test_same_inputs_give_same_bytes(tmp_path, graspxl_example, open_hand):
    digests = []
    for run in ("a", "b"):
        r = _run(graspxl_example, open_hand, graspxl_example)
        for name in ("objects", "sequences", "grasps", "rejects"):
            tables.write_table(getattr(r, name), tmp_path / run / f"{name}.parquet")
        digests.append([hashlib.sha256((tmp_path / run / f"{n}.parquet").read_bytes()).hexdigest()
                        for n in ("objects", "sequences", "grasps", "rejects")])
    assert digests[0] == digests[1]


def test_split_is_stable_and_about_80_20():
    ids = [f"obj{i:04d}" for i in range(2000)]
    splits = [split_for(i, 0.2) for i in ids]
    assert 0.17 < splits.count("test") / len(ids) < 0.23
    assert [split_for(i, 0.2) for i in ids[:100]] == splits[:100]


def test_missing_root_is_a_clear_error(tmp_path, open_hand):
    with pytest.raises(FileNotFoundError, match="GraspXL root"):
        _run(tmp_path / "nope", open_hand, tmp_path)


def test_a_negative_lift_threshold_is_refused(tmp_path, open_hand):
    with pytest.raises(ValueError, match="lift_threshold_m must be above 0"):
        ingest(tmp_path, "original", None, "auto", open_hand, -1.0, 0.2, tmp_path)
