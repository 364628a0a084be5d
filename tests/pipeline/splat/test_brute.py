import numpy as np
import torch

from pipeline.splat.brute import composite, project


def _camera(width=16, height=12, f=20.0):
    K = torch.tensor([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1]], dtype=torch.float64)[None]
    return torch.eye(4, dtype=torch.float64)[None], K


def _scene(n=5, seed=0):
    g = torch.Generator().manual_seed(seed)
    means = torch.randn(n, 3, generator=g, dtype=torch.float64) * 0.2 + torch.tensor([0, 0, 2.0],
                                                                                       dtype=torch.float64)
    return (means, torch.randn(n, 4, generator=g, dtype=torch.float64), torch.full((n, 3), -2.0,
            dtype=torch.float64) + 0.3 * torch.randn(n, 3, generator=g, dtype=torch.float64),
            torch.rand(n, generator=g, dtype=torch.float64) * 0.8 + 0.1,
            torch.rand(n, 3, generator=g, dtype=torch.float64))


def _render(means, quats, log_scales, opac, colors, width=16, height=12):
    view, K = _camera(width, height)
    m2, con, depth, valid = project(means, quats, log_scales, view, K, width, height)
    return composite(m2, con, colors, opac, depth, valid, width, height)


def test_a_single_gaussian_peaks_at_its_projection():
    means = torch.tensor([[0.15, -0.05, 2.0]], dtype=torch.float64)
    rgb, alpha, depth = _render(means, torch.tensor([[1.0, 0, 0, 0]], dtype=torch.float64),
                                torch.full((1, 3), -3.0, dtype=torch.float64), torch.tensor([0.9], dtype=torch.float64),
                                torch.ones(1, 3, dtype=torch.float64))
    y, x = np.unravel_index(alpha[0, ..., 0].argmax().item(), (12, 16))
    assert (x + 0.5, y + 0.5) == (20 * 0.15 / 2 + 8, -20 * 0.05 / 2 + 6)  # pixel centre at the projection
    assert alpha.max() <= 0.9 and torch.allclose(depth[alpha > 0.01], torch.tensor(2.0, dtype=torch.float64))


def test_behind_camera_zero_opacity_and_empty_scenes_show_background():
    means, quats, scales, opac, colors = _scene()
    bg = torch.tensor([0.2, 0.4, 0.6], dtype=torch.float64)
    view, K = _camera()
    for m, o in ((means * torch.tensor([1, 1, -1.0], dtype=torch.float64), opac), (means, opac * 0),
                 (means[:0], opac[:0])):
        m2, con, depth, valid = project(m, quats[: len(m)], scales[: len(m)], view, K, 16, 12)
        rgb, alpha, _ = composite(m2, con, colors[: len(m)], o, depth, valid, 16, 12, bg)
        assert torch.allclose(rgb, bg.expand_as(rgb)) and torch.all(alpha == 0)


def test_transmittance_stop_and_alpha_clamp():
    n = 40
    means = torch.tensor([[0.0, 0.0, 2.0 + 0.01 * i] for i in range(n)], dtype=torch.float64)
    _, alpha, _ = _render(means, torch.tensor([[1.0, 0, 0, 0]] * n, dtype=torch.float64),
                          torch.full((n, 3), -1.0, dtype=torch.float64), torch.full((n,), 0.999, dtype=torch.float64),
                          torch.ones(n, 3, dtype=torch.float64), 1, 1)
    assert 1 - alpha.item() > 1e-4  # compositing stopped before transmittance fell under 1e-4


def test_gradients_match_finite_differences():
    means, quats, scales, opac, colors = _scene(n=3, seed=1)
    inputs = tuple(t.clone().requires_grad_() for t in (means, quats, scales, opac, colors))

    def loss(*args):
        rgb, alpha, depth = _render(*args, width=8, height=6)
        return (rgb * torch.linspace(0, 1, 3, dtype=torch.float64)).sum() + alpha.sum()

    assert torch.autograd.gradcheck(loss, inputs, eps=1e-6, atol=1e-5)

