"""Image losses and metrics of 3DGS fitting: L1, SSIM (11 x 11 Gaussian window, sigma 1.5) and PSNR."""

from __future__ import annotations

import functools

import torch
from torch import Tensor

SSIM_WEIGHT = 0.2  # the paper's and gsplat's loss: 0.8 L1 + 0.2 (1 - SSIM)


@functools.cache
def _kernel(size: int = 11, sigma: float = 1.5) -> Tensor:  # -> [size], sums to 1
    x = torch.arange(size, dtype=torch.float64) - size // 2
    g = torch.exp(-x**2 / (2 * sigma**2))
    return g / g.sum()


def _blur(t: Tensor) -> Tensor:  # [B, C, H, W] -> [B, C, H, W]
    """The 11 x 11 Gaussian window, zero-padded, applied as its two 1D passes (the window is separable)."""
    g, channels = _kernel().to(t), t.shape[1]
    r = g.numel() // 2
    t = torch.nn.functional.conv2d(t, g.view(1, 1, 1, -1).expand(channels, 1, 1, -1), padding=(0, r), groups=channels)
    return torch.nn.functional.conv2d(t, g.view(1, 1, -1, 1).expand(channels, 1, -1, 1), padding=(r, 0),
                                      groups=channels)


def ssim(a: Tensor, b: Tensor) -> Tensor:  # [B, H, W, 3] in [0, 1] -> [B]
    """Mean structural similarity per image, zero-padded at the borders as in the 3DGS code."""
    x, y = a.permute(0, 3, 1, 2), b.permute(0, 3, 1, 2)
    mx, my, xx, yy, xy = _blur(torch.cat([x, y, x * x, y * y, x * y], 1)).chunk(5, 1)
    sxx, syy, sxy = xx - mx * mx, yy - my * my, xy - mx * my
    c1, c2 = 0.01**2, 0.03**2
    value = ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sxx + syy + c2))
    return value.mean(dim=(1, 2, 3))


def photometric_loss(render: Tensor, target: Tensor) -> Tensor:  # [B, H, W, 3] -> scalar
    """0.8 L1 + 0.2 (1 - SSIM), averaged over the batch."""
    l1 = (render - target).abs().mean()
    return (1 - SSIM_WEIGHT) * l1 + SSIM_WEIGHT * (1 - ssim(render, target).mean())


def photometric_loss_per_image(render: Tensor, target: Tensor) -> Tensor:  # [B, H, W, 3] -> [B]
    """0.8 L1 + 0.2 (1 - SSIM) of each image."""
    l1 = (render - target).abs().mean(dim=(1, 2, 3))
    return (1 - SSIM_WEIGHT) * l1 + SSIM_WEIGHT * (1 - ssim(render, target))


def psnr(render: Tensor, target: Tensor) -> Tensor:  # [B, H, W, 3] in [0, 1] -> [B] dB
    """Peak signal-to-noise ratio per image."""
    mse = ((render - target) ** 2).mean(dim=(1, 2, 3))
    return -10 * torch.log10(mse.clamp_min(1e-12))
