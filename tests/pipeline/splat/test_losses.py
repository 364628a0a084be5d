import math

import torch

from pipeline.splat.losses import photometric_loss, psnr, ssim


def test_identical_images_score_perfectly():
    x = torch.rand(2, 24, 24, 3, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(ssim(x, x), torch.ones(2))
    assert photometric_loss(x, x).abs() < 1e-6


def test_psnr_of_a_uniform_error():
    x = torch.zeros(1, 8, 8, 3)
    assert math.isclose(psnr(x + 0.1, x).item(), 20.0, rel_tol=1e-5)


def test_ssim_drops_with_noise_and_loss_is_differentiable():
    g = torch.Generator().manual_seed(1)
    x = torch.rand(1, 32, 32, 3, generator=g)
    noisy = (x + 0.2 * torch.randn(x.shape, generator=g)).clamp(0, 1).requires_grad_()
    assert ssim(noisy, x).item() < 0.9
    photometric_loss(noisy, x).backward()
    assert torch.isfinite(noisy.grad).all() and noisy.grad.abs().sum() > 0


def test_separable_ssim_equals_the_full_11x11_window():
    g = torch.Generator().manual_seed(2)
    a, b = (torch.rand(2, 30, 26, 3, generator=g, dtype=torch.float64) for _ in range(2))
    x = torch.arange(11, dtype=torch.float64) - 5
    w = torch.exp(-x**2 / (2 * 1.5**2))
    window = (w[:, None] * w[None, :] / w.sum() ** 2).expand(3, 1, 11, 11)
    conv = lambda t: torch.nn.functional.conv2d(t.permute(0, 3, 1, 2), window, padding=5, groups=3)  # noqa: E731
    mx, my = conv(a), conv(b)
    sxx, syy, sxy = conv(a * a) - mx**2, conv(b * b) - my**2, conv(a * b) - mx * my
    full = ((2 * mx * my + 1e-4) * (2 * sxy + 9e-4)) / ((mx**2 + my**2 + 1e-4) * (sxx + syy + 9e-4))
    torch.testing.assert_close(ssim(a, b), full.mean(dim=(1, 2, 3)), atol=1e-12, rtol=0)
