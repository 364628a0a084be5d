import pytest
import torch

from pipeline.splat import brute, reference


def _scene(n: int, seed: int):
    g = torch.Generator().manual_seed(seed)
    d = torch.float64
    means = torch.randn(n, 3, generator=g, dtype=d) * torch.tensor([0.6, 0.4, 0.3], dtype=d) + torch.tensor(
        [0, 0, 2.0], dtype=d)
    return (means, torch.randn(n, 4, generator=g, dtype=d), -3 + 0.6 * torch.randn(n, 3, generator=g, dtype=d),
            torch.rand(n, generator=g, dtype=d), torch.rand(n, 3, generator=g, dtype=d))


def _cameras(width: int, height: int):
    K = torch.tensor([[40.0, 0, width / 2], [0, 40.0, height / 2], [0, 0, 1]], dtype=torch.float64)
    view2 = torch.eye(4, dtype=torch.float64)
    view2[:3, 3] = torch.tensor([0.2, -0.1, 0.3])
    return torch.stack([torch.eye(4, dtype=torch.float64), view2]), torch.stack([K, K])


@pytest.mark.parametrize("width,height,n", [(40, 24, 60), (1, 1, 5), (17, 33, 30)])
def test_tiles_match_the_dense_oracle(width, height, n):
    means, quats, scales, opac, colors = _scene(n, seed=width)
    views, Ks = _cameras(width, height)
    bg = torch.tensor([0.1, 0.2, 0.3], dtype=torch.float64)
    m2, con, depth, valid = brute.project(means, quats, scales, views, Ks, width, height)
    dense = brute.rasterize(m2, con, colors, opac, depth, valid, width, height, bg)
    tiled = reference.render(means, quats, scales, opac, colors, views, Ks, width, height, bg)
    for a, b in zip(dense, tiled):
        torch.testing.assert_close(a, b, atol=3e-3, rtol=0)  # pixels beyond a Gaussian's radius differ < 1/255


def test_tiled_gradients_are_finite_and_nonzero():
    means, quats, scales, opac, colors = (t.requires_grad_() for t in _scene(20, seed=3))
    views, Ks = _cameras(24, 24)
    rgb, alpha, _ = reference.render(means, quats, scales, opac, colors, views, Ks, 24, 24)
    (rgb.sum() + alpha.sum()).backward()
    for t in (means, quats, scales, opac, colors):
        assert torch.isfinite(t.grad).all() and t.grad.abs().sum() > 0
