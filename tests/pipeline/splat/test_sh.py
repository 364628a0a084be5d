import math

import pytest
import torch

from pipeline.render.cameras import fibonacci_directions
from pipeline.splat.sh import sh_basis, sh_colors, sh_degree


def test_basis_is_orthonormal_on_the_sphere():
    dirs = torch.as_tensor(fibonacci_directions(20000, upper_only=False), dtype=torch.float64)
    basis = sh_basis(dirs, 3)  # [P, 16]
    gram = basis.T @ basis * (4 * math.pi / len(dirs))
    torch.testing.assert_close(gram, torch.eye(16, dtype=torch.float64), atol=2e-3, rtol=0)


def test_degree_zero_is_the_dc_colour_and_degree_one_follows_the_view():
    sh = torch.zeros(1, 4, 3, dtype=torch.float64)
    sh[0, 2] = 1.0  # the z-aligned degree-1 coefficient
    views = torch.eye(4, dtype=torch.float64).repeat(2, 1, 1)
    views[1, 2, 3] = -4.0  # second camera centred at z = 4, beyond the Gaussian: the view direction flips
    colors = sh_colors(sh, torch.tensor([[0.0, 0, 2]], dtype=torch.float64), views)
    assert torch.allclose(colors[0], torch.full((1, 3), 0.5 + 0.4886025119029199, dtype=torch.float64))
    assert torch.allclose(colors[1], torch.full((1, 3), 0.5 - 0.4886025119029199, dtype=torch.float64))
    assert torch.all(sh_colors(torch.full((1, 1, 3), -10.0), torch.zeros(1, 3), views.float()) == 0)


def test_degree_is_checked():
    assert sh_degree(torch.zeros(2, 9, 3)) == 2
    with pytest.raises(ValueError, match="K in 1, 4, 9, 16"):
        sh_degree(torch.zeros(2, 5, 3))
