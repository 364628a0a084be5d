"""Random Gaussian scenes and cameras shared by the rasteriser tests."""

from __future__ import annotations

import torch

D = torch.float64


def scene(n: int, seed: int, sh_coeffs: int = 4, dtype: torch.dtype = D) -> list[torch.Tensor]:
    """means, quats, log-scales, opacity logits, SH [n, sh_coeffs, 3] in front of the identity camera."""
    g = torch.Generator().manual_seed(seed)
    means = torch.randn(n, 3, generator=g, dtype=D) * torch.tensor([0.6, 0.4, 0.3], dtype=D) + torch.tensor(
        [0, 0, 2.0], dtype=D)
    out = [means, torch.randn(n, 4, generator=g, dtype=D), -3 + 0.6 * torch.randn(n, 3, generator=g, dtype=D),
           torch.logit(torch.rand(n, generator=g, dtype=D) * 0.98 + 0.01),
           0.5 * torch.randn(n, sh_coeffs, 3, generator=g, dtype=D)]
    return [t.to(dtype) for t in out]


def cameras(width: int, height: int, dtype: torch.dtype = D) -> tuple[torch.Tensor, torch.Tensor]:
    """Two cameras [2, 4, 4] and intrinsics [2, 3, 3] with an off-centre principal point."""
    K = torch.tensor([[40.0, 0, width / 2 + 1.3], [0, 45.0, height / 2 - 0.7], [0, 0, 1]], dtype=dtype)
    second = torch.eye(4, dtype=dtype)
    second[:3, :3] = torch.tensor([[0.96, 0.0, -0.28], [0.0, 1.0, 0.0], [0.28, 0.0, 0.96]], dtype=dtype)
    second[:3, 3] = torch.tensor([0.2, -0.1, 0.3], dtype=dtype)
    return torch.stack([torch.eye(4, dtype=dtype), second]), torch.stack([K, K])
