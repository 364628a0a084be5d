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
