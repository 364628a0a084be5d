import numpy as np
import pytest

from pipeline.handsplat.fit import HandFitSettings
from pipeline.render.views import RenderSettings
from pipeline.splat.objects import ObjectFitSettings
from pipeline.steps.fit_hand import fit_hand_views, grasp_check
from pipeline.steps.fit_objects import fit_objects
from pipeline.steps.render import render_dataset

RENDER = RenderSettings(size=32, object_views=8, heldout_every=4, grasp_views=2, hand_poses=4, hand_views=3)


@pytest.fixture(scope="module")
def rendered(one_object_dataset, open_hand):
    root, t = one_object_dataset
    views, poses, _ = render_dataset(t.objects, t.grasps, t.sequences, open_hand, RENDER, root / "renders", root)
    obj = ObjectFitSettings(gaussians=1500, sh_degree=1, iterations=150)
    splats, _ = fit_objects(t.objects, views, obj, root / "splats", root)
    return root, t, views, poses, splats


def test_the_hand_model_learns_the_held_out_pose(rendered, open_hand):
    root, _, views, poses, _ = rendered
    _, before, _ = fit_hand_views(open_hand, views, poses, HandFitSettings(per_face=1, iterations=1), root)
    model, scores, pairs = fit_hand_views(open_hand, views, poses, HandFitSettings(per_face=1, iterations=120), root)
    held_out = {r["pose_id"] for r in poses.to_pylist() if r["split"] == "test"}
    assert set(scores.column("pose_id").to_pylist()) == held_out and scores.num_rows == 3
    gain = np.mean(scores.column("psnr").to_pylist()) - np.mean(before.column("psnr").to_pylist())
    assert gain > 3 and len(pairs) == 3
    assert model.face_index.max() < len(open_hand.sealed_faces) and len(model.face_index) == len(model)


def test_grasp_views_are_re_rendered_from_the_models(rendered, open_hand):
    root, t, views, poses, splats = rendered
    hand, _, _ = fit_hand_views(open_hand, views, poses, HandFitSettings(per_face=1, iterations=120), root)
    check, pairs = grasp_check(open_hand, hand, t.grasps, views, splats, root)
    grasp_views = [r for r in views.to_pylist() if r["kind"] == "grasp"]
    assert check.num_rows == len(grasp_views) > 0 and pairs
    assert min(check.column("psnr").to_pylist()) > 17  # tiny fits at 32 px (the default's: docs)
