import torch

from pipeline.core.rotations import axis_angle_to_matrix
from pipeline.hand import HandLayer
from pipeline.hand.frames import to_camera, to_object


def test_camera_frame_hand_is_the_object_frame_hand_seen_by_the_camera(open_hand):
    layer = HandLayer(open_hand)
    g = torch.Generator().manual_seed(0)
    rot = axis_angle_to_matrix(torch.randn(3, 3, generator=g))
    pose, betas = 0.3 * torch.randn(3, 45, generator=g), torch.randn(3, 10, generator=g)
    transl = 0.1 * torch.randn(3, 3, generator=g)
    c2o = torch.eye(4).repeat(3, 1, 1)
    c2o[:, :3, :3] = axis_angle_to_matrix(torch.randn(3, 3, generator=g))
    c2o[:, :3, 3] = torch.randn(3, 3, generator=g)
    offset = layer(rot, pose, betas).joints[:, 0] - (rot @ torch.zeros(3, 3, 1))[..., 0]  # J0 (no rotation moves it)
    in_object = layer(rot, pose, betas, transl).vertices
    rc, tc = to_camera(rot, transl, offset, c2o)
    in_camera = layer(rc, pose, betas, tc).vertices
    w2c = torch.linalg.inv(c2o)
    expected = torch.einsum("nij,nvj->nvi", w2c[:, :3, :3], in_object) + w2c[:, None, :3, 3]
    torch.testing.assert_close(in_camera, expected, atol=1e-5, rtol=0)
    back_rot, back_transl = to_object(rc, tc, offset, c2o)
    torch.testing.assert_close(back_rot, rot, atol=1e-5, rtol=0)
    torch.testing.assert_close(back_transl, transl, atol=1e-5, rtol=0)
