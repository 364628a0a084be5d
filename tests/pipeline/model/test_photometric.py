import numpy as np
import torch
import trimesh

from pipeline.core.camera import look_at
from pipeline.hand import HandLayer
from pipeline.handsplat.model import bind_to_faces
from pipeline.handsplat.scene import render_scene
from pipeline.model.data import Examples, GraspViews
from pipeline.model.photometric import PERTURBATIONS, discrimination
from pipeline.model.regressor import Prediction
from pipeline.splat.gaussians import surface_init


def _scene(open_hand):
    """A box, the bound hand beside it (camera frame = object frame) and four views whose targets are the scene's
    own renders: the ground truth reproduces them exactly."""
    layer = HandLayer(open_hand)
    box = trimesh.creation.box((0.06, 0.06, 0.06))
    box.visual.vertex_colors = [200, 60, 60, 255]
    obj, hand = surface_init(box, 400, 0), bind_to_faces(open_hand, 1, 0)
    with torch.no_grad():
        hand.sh[:, 0] = torch.linspace(-1.5, 1.5, len(hand))[:, None]  # a hand with visible texture
    j0 = torch.as_tensor(open_hand.rest_joints()[0], dtype=torch.float32)
    e = Examples(["g"], ["box"], torch.zeros(1, 3, 8, 8), torch.eye(3)[None], torch.zeros(1, 45), torch.zeros(1, 10),
                 torch.tensor([[0.0, -0.09, 0.0]]) - j0, j0[None], torch.eye(4)[None], torch.eye(3)[None])
    c2w = np.stack([look_at(0.35 * np.array(d, float), np.zeros(3)) for d in ((1, -1, 1), (-1, -1, 1), (0, -1, 0.3),
                                                                             (1, 0.2, 1))])
    viewmats = torch.linalg.inv(torch.as_tensor(c2w, dtype=torch.float32))
    Ks = torch.tensor([[60.0, 0, 24], [0, 60, 24], [0, 0, 1]]).repeat(4, 1, 1)
    with torch.no_grad():
        targets = render_scene(hand, layer, layer.sealed_faces, e.wrist_rot, layer.full_pose(e.hand_pose), e.betas,
                               e.transl, [obj], None, viewmats[None], Ks[None], 48, 48, torch.ones(3), "cpu").rgb[0]
    return e, GraspViews({"g": targets.clamp(0, 1)}, {"g": viewmats}, {"g": Ks}), hand, {"box": obj}, layer


def test_the_ground_truth_scores_lowest_when_it_reproduces_the_target(open_hand):
    e, views, hand, objects, layer = _scene(open_hand)
    far = Prediction(torch.eye(3)[None], layer.full_pose(torch.zeros(1, 45)), e.transl + 0.05, torch.zeros(1, 3),
                     torch.zeros(1, 21, 2))
    losses = discrimination(e, [0], views, hand, objects, layer, far, "cpu")
    assert set(losses) == {"ground_truth", *PERTURBATIONS} and all(len(v) == 4 for v in losses.values())
    assert losses["ground_truth"].max() < 1e-4
    for name in PERTURBATIONS:
        assert (losses[name] > losses["ground_truth"] + 1e-3).all(), name
