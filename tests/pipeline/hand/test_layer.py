import numpy as np
import pytest
import torch

from pipeline.core.rotations import axis_angle_to_matrix
from pipeline.hand import HandLayer
from pipeline.hand.layer import OPENPOSE_ORDER


@pytest.fixture(scope="module")
def layer64(open_hand):
    return HandLayer(open_hand, flat_hand_mean=True, dtype=torch.float64)


def _random(batch: int, seed: int = 0, scale: float = 0.4):
    g = torch.Generator().manual_seed(seed)
    return (torch.randn(batch, 3, generator=g, dtype=torch.float64), scale * torch.randn(batch, 45, generator=g,
            dtype=torch.float64), torch.randn(batch, 10, generator=g, dtype=torch.float64))


def test_rest_pose_is_the_template(layer64, open_hand):
    out = layer64(torch.zeros(1, 3, dtype=torch.float64), torch.zeros(1, 45, dtype=torch.float64))
    np.testing.assert_allclose(out.vertices[0].numpy(), open_hand.v_template, atol=1e-12)
    assert out.vertices.shape == (1, 778, 3) and out.joints.shape == (1, 16, 3) and out.joints21.shape == (1, 21, 3)


def test_joints_equal_the_regressor_output(layer64, open_hand):
    _, _, betas = _random(2)
    out = layer64(torch.zeros(2, 3, dtype=torch.float64), torch.zeros(2, 45, dtype=torch.float64), betas)
    regressed = torch.einsum("jv,bvk->bjk", layer64.J_regressor, out.vertices)
    torch.testing.assert_close(out.joints, regressed)
    np.testing.assert_allclose(out.joints21[:, 16:].numpy(), out.vertices[:, open_hand.tip_vertices].numpy())


def test_global_rotation_pivots_about_the_wrist(layer64, open_hand):
    rot, _, _ = _random(3)
    out = layer64(rot, torch.zeros(3, 45, dtype=torch.float64))
    j0 = torch.as_tensor(open_hand.rest_joints()[0])
    r = axis_angle_to_matrix(rot)
    expected = torch.einsum("bkl,vl->bvk", r, torch.as_tensor(open_hand.v_template) - j0) + j0
    torch.testing.assert_close(out.vertices, expected)
    torch.testing.assert_close(out.joints[:, 0], j0.expand(3, 3))


def test_translation_moves_everything(layer64):
    rot, pose, betas = _random(2)
    t = torch.tensor([[0.1, -0.2, 0.3], [0.0, 0.5, 0.0]], dtype=torch.float64)
    a, b = layer64(rot, pose, betas), layer64(rot, pose, betas, t)
    torch.testing.assert_close(b.vertices, a.vertices + t[:, None])
    torch.testing.assert_close(b.transforms[:, :, :3, 3], a.transforms[:, :, :3, 3] + t[:, None])


def test_rotation_matrices_and_axis_angle_agree(open_hand):
    rot, pose, betas = _random(4)
    for flat in (True, False):
        layer = HandLayer(open_hand, flat_hand_mean=flat, dtype=torch.float64)
        absolute = pose if flat else pose + layer.hands_mean
        mats = axis_angle_to_matrix(absolute.reshape(4, 15, 3))
        a = layer(rot, pose, betas)
        b = layer(axis_angle_to_matrix(rot), mats, betas)
        torch.testing.assert_close(a.vertices, b.vertices)


def test_pca_with_all_components_equals_axis_angle(open_hand):
    rot, pose, _ = _random(2)
    full = HandLayer(open_hand, dtype=torch.float64)
    pca = HandLayer(open_hand, use_pca=True, num_pca_comps=45, dtype=torch.float64)
    coeffs = pose @ pca.components.T
    torch.testing.assert_close(pca(rot, coeffs).vertices, full(rot, pose).vertices)


def test_gradients_are_finite_at_and_away_from_zero(layer64):
    for scale in (0.0, 0.5):
        rot, pose, betas = (x.requires_grad_() for x in _random(2, seed=3, scale=scale))
        if scale == 0.0:
            rot.data.zero_()
        out = layer64(rot, pose, betas, torch.zeros(2, 3, dtype=torch.float64, requires_grad=True))
        (out.vertices.square().sum() + out.joints21.sum()).backward()
        for x in (rot, pose, betas):
            assert torch.isfinite(x.grad).all() and x.grad.abs().sum() > 0


def test_gradient_matches_finite_differences(layer64):
    rot, pose, betas = _random(1, seed=5)
    rot.requires_grad_()
    loss = lambda r: layer64(r, pose, betas).joints21.square().sum()  # noqa: E731
    assert torch.autograd.gradcheck(loss, (rot,), eps=1e-6, atol=1e-6)


def test_openpose_order(open_hand):
    rot, pose, _ = _random(1)
    mano = HandLayer(open_hand)(rot.float(), pose.float()).joints21
    openpose = HandLayer(open_hand, joint_order="openpose")(rot.float(), pose.float()).joints21
    torch.testing.assert_close(openpose, mano[:, list(OPENPOSE_ORDER)])
    assert OPENPOSE_ORDER[4] == 16 and OPENPOSE_ORDER[8] == 17  # thumb tip, then index tip


def test_rodrigues_matches_scipy():
    from scipy.spatial.transform import Rotation

    g = torch.Generator().manual_seed(1)
    v = torch.randn(100, 3, generator=g, dtype=torch.float64) * 1.5
    expected = torch.as_tensor(Rotation.from_rotvec(v.numpy()).as_matrix())
    torch.testing.assert_close(axis_angle_to_matrix(v), expected)
    torch.testing.assert_close(axis_angle_to_matrix(torch.zeros(1, 3, dtype=torch.float64)),
                               torch.eye(3, dtype=torch.float64)[None])


def test_bad_options_are_refused(open_hand):
    with pytest.raises(ValueError, match="joint_order"):
        HandLayer(open_hand, joint_order="smplx")
    with pytest.raises(ValueError, match="num_pca_comps"):
        HandLayer(open_hand, use_pca=True, num_pca_comps=0)
