import torch

from pipeline.core.rotations import axis_angle_to_matrix, matrix_to_quaternion, quat_to_rotmat, quaternion_multiply

D = torch.float64


def test_matrix_to_quaternion_inverts_the_rotation_matrix_everywhere():
    g = torch.Generator().manual_seed(0)
    rotvecs = torch.cat([torch.randn(500, 3, generator=g, dtype=D) * 2,
                         torch.tensor([[0.0, 0, 0], [torch.pi, 0, 0], [0, torch.pi, 0], [0, 0, torch.pi]], dtype=D)])
    mats = axis_angle_to_matrix(rotvecs)
    q = matrix_to_quaternion(mats)
    torch.testing.assert_close(quat_to_rotmat(q), mats, atol=1e-12, rtol=0)
    assert (q[:, 0] >= 0).all() and torch.allclose(q.norm(dim=-1), torch.ones(len(q), dtype=D))


def test_quaternion_product_composes_rotations():
    g = torch.Generator().manual_seed(1)
    a, b = torch.randn(50, 4, generator=g, dtype=D), torch.randn(50, 4, generator=g, dtype=D)
    torch.testing.assert_close(quat_to_rotmat(quaternion_multiply(a, b)), quat_to_rotmat(a) @ quat_to_rotmat(b),
                               atol=1e-12, rtol=0)


def test_matrix_to_quaternion_has_finite_gradients():
    rotvec = torch.tensor([[0.3, -0.2, 0.1], [0.0, 0.0, 0.0]], dtype=D, requires_grad=True)
    matrix_to_quaternion(axis_angle_to_matrix(rotvec)).sum().backward()
    assert torch.isfinite(rotvec.grad).all()
