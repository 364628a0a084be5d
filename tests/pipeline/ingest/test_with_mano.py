"""Checks that need the licensed MANO model: run when GRASPLAT_MANO_MODEL names MANO_RIGHT.pkl."""

import os

import numpy as np
import pytest
import torch
import trimesh
from scipy.spatial import cKDTree

from pipeline.hand import HandLayer, load_hand
from pipeline.steps.ingest import ingest


@pytest.fixture(scope="module")
def mano():
    path = os.environ.get("GRASPLAT_MANO_MODEL", "")
    if not path or not os.path.isfile(path):
        pytest.skip("set GRASPLAT_MANO_MODEL to MANO_RIGHT.pkl to run the MANO checks")
    return load_hand(path)


def test_graspxl_fingertips_touch_the_object_with_mano(graspxl_example, mano):
    result = ingest(graspxl_example, "original", None, "auto", mano, 0.005, 0.2, graspxl_example)
    grasps, objects = result.grasps.to_pandas(), result.objects.to_pandas().set_index("object_id")
    layer = HandLayer(mano, dtype=torch.float64)

    def t(col):
        return torch.as_tensor(np.stack(grasps[col].to_numpy()), dtype=torch.float64)

    tips = layer(t("hand_rot"), t("hand_pose"), None, t("hand_trans")).joints21[:, 16:].numpy()
    closest = []
    for tip, object_id in zip(tips, grasps.object_id, strict=True):
        mesh = trimesh.load(graspxl_example / objects.loc[object_id, "mesh_path"], force="mesh")
        points, _ = trimesh.sample.sample_surface(mesh, 20000, seed=0)
        closest.append(cKDTree(points).query(tip)[0].min())
    assert np.median(closest) < 0.02  # FACTS: about 1.0-1.4 cm (finger thickness) with the right conventions


def test_the_sealed_mano_hand_is_closed(mano):
    mesh = trimesh.Trimesh(mano.v_template, mano.sealed_faces, process=False)
    assert len(mano.sealed_faces) == len(mano.faces) + 14  # one 16-vertex wrist loop, as the open asset's
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0


def test_auto_picks_the_original_convention_with_mano_and_no_open_hand_warning(graspxl_example, mano, caplog):
    caplog.set_level("INFO", "grasplat.ingest")
    result = ingest(graspxl_example, "auto", None, "auto", mano, 0.005, 0.2, graspxl_example)
    assert "auto chose original" in caplog.text and "open hand asset" not in caplog.text
    assert np.isfinite(np.stack(result.grasps.to_pandas().tip_distance)).all()
