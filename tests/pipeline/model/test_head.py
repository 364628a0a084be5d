import math

import torch

from pipeline.core.rotations import axis_angle_to_matrix, matrix_to_rotation_6d, rotation_6d_to_matrix
from pipeline.model.backbone import SmallBackbone
from pipeline.model.head import GraspHead, positional_encoding_2d, soft_argmax
from pipeline.model.losses import WEIGHTS, ManoTerms, alpha_schedule, mano_losses


def test_soft_argmax_recovers_a_known_peak():
    maps = torch.full((1, 21, 9, 12), -10.0)
    maps[0, :, 6, 3] = 10.0  # row 6, column 3
    heat, joints = soft_argmax(maps, torch.full((21,), 5.0))
    torch.testing.assert_close(joints[0], torch.tensor([[3.0, 6.0]]).expand(21, 2), atol=1e-4, rtol=0)
    torch.testing.assert_close(heat.sum((2, 3)), torch.ones(1, 21))


def test_6d_round_trip_and_gram_schmidt():
    mats = axis_angle_to_matrix(torch.randn(100, 3, generator=torch.Generator().manual_seed(0)))
    torch.testing.assert_close(rotation_6d_to_matrix(matrix_to_rotation_6d(mats)), mats, atol=1e-6, rtol=0)
    noisy = rotation_6d_to_matrix(torch.randn(100, 6, generator=torch.Generator().manual_seed(1)))
    torch.testing.assert_close(noisy.transpose(-1, -2) @ noisy, torch.eye(3).expand(100, 3, 3), atol=1e-5, rtol=0)


def test_positional_encoding_follows_the_sine_formula():
    pe = positional_encoding_2d(4, 5, 8)
    assert pe.shape == (4, 5, 16)
    assert math.isclose(pe[2, 3, 0].item(), math.sin(2.0), rel_tol=1e-6)  # y channel 0
    assert math.isclose(pe[2, 3, 8 + 3].item(), math.cos(3.0 / 10000 ** (2 / 8)), rel_tol=1e-5)  # x channel 3


def test_head_shapes_gradients_and_identity_start():
    backbone = SmallBackbone(channels=32, stride=16)
    head = GraspHead(32)
    images = torch.rand(2, 3, 64, 64, requires_grad=True)
    out = head(backbone(images))
    assert out.heatmaps.shape == (2, 21, 4, 4) and out.joints2d.shape == (2, 21, 2)
    assert out.wrist_6d.shape == (2, 6) and out.joints_6d.shape == (2, 15, 6) and out.transl_norm.shape == (2, 3)
    torch.testing.assert_close(rotation_6d_to_matrix(out.joints_6d), torch.eye(3).expand(2, 15, 3, 3), atol=0.1,
                               rtol=0)
    (out.wrist_6d.sum() + out.joints_6d.sum() + out.transl_norm.sum() + out.joints2d.sum()).backward()
    for p in [*head.parameters(), *backbone.parameters()]:
        assert p.grad is not None and torch.isfinite(p.grad).all()


def test_mano_loss_terms_weights_and_alpha_endpoints():
    b = 2
    gt = ManoTerms(verts=torch.zeros(b, 778, 3), joints=torch.zeros(b, 21, 3),
                   rotations=torch.eye(3).expand(b, 16, 3, 3), transl=torch.zeros(b, 3),
                   joints2d=torch.zeros(b, 21, 2))
    pred = ManoTerms(verts=torch.full((b, 778, 3), 10.0), joints=torch.full((b, 21, 3), 1.0),
                     rotations=torch.eye(3).expand(b, 16, 3, 3), transl=torch.ones(b, 3),
                     joints2d=torch.full((b, 21, 2), 0.1))
    terms = mano_losses(pred, gt)
    assert math.isclose(terms["verts"].item(), 1e-4 * 300, rel_tol=1e-6)
    assert math.isclose(terms["joints"].item(), 1e-4 * 3, rel_tol=1e-6)
    assert math.isclose(terms["transl"].item(), 10 * 3, rel_tol=1e-6) and terms["pose"] == 0 and terms["reg"] == 0
    assert math.isclose(terms["joints2d"].item(), 100 * 0.02, rel_tol=1e-5)
    assert math.isclose(terms["mano"].item(), 0.03 + 0.0003 + 30, rel_tol=1e-6)  # L_mano: the paper's five
    no_pose = mano_losses(pred, gt, dict(WEIGHTS, pose=0.0, transl=0.0))
    assert no_pose["transl"] == 0
    assert alpha_schedule(0, 11) == 1.0 and abs(alpha_schedule(10, 11)) < 1e-12 and alpha_schedule(5, 11) == 0.5
    assert alpha_schedule(4, 11, warmup=4) == 1.0 and alpha_schedule(7, 11, warmup=4) == 0.5
    assert abs(alpha_schedule(10, 11, warmup=4)) < 1e-12  # the last epoch is photometric only, as in the paper
    assert alpha_schedule(0, 1) == 1.0 and alpha_schedule(3, 4, warmup=3) == 1.0  # one epoch left: MANO only


def test_an_untrained_head_starts_at_the_given_grasp():
    g = torch.Generator().manual_seed(0)
    start = axis_angle_to_matrix(torch.randn(16, 3, generator=g))
    head = GraspHead(64)
    head.start_at(start)
    out = head(torch.randn(2, 4, 4, 64, generator=g))
    got = rotation_6d_to_matrix(torch.cat([out.wrist_6d[:, None], out.joints_6d], 1))
    angle = torch.arccos(((got.transpose(-1, -2) @ start).diagonal(dim1=-2, dim2=-1).sum(-1) - 1).clamp(-2, 2) / 2)
    assert angle.max() < 0.1 and out.transl_norm.abs().max() < 0.1
