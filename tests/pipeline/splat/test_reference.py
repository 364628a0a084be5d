import pytest
import torch

from pipeline.splat import brute, reference
from tests.pipeline.splat.scenes import cameras, scene


@pytest.mark.parametrize("width,height,n", [(40, 24, 60), (1, 1, 5), (17, 33, 30)])
def test_tiles_match_the_dense_oracle(width, height, n):
    means, quats, scales, logits, sh = scene(n, seed=width, sh_coeffs=1)
    views, Ks = cameras(width, height)
    opac, colors = torch.sigmoid(logits), sh[:, 0].expand(2, -1, -1)
    m2, con, depth, valid = brute.project(means, quats, scales, views, Ks, width, height)
    dense = brute.composite(m2, con, colors, opac, depth, valid, width, height)
    radii = reference.screen_radii(m2, con, opac, valid, width, height)
    tiled = reference.composite(m2, con, colors, opac, depth, radii, width, height)
    torch.testing.assert_close(dense[0], tiled[0], atol=1e-3, rtol=0)  # only beyond the 3.33-sigma cap
    torch.testing.assert_close(dense[1], tiled[1], atol=1e-3, rtol=0)


def test_radii_cull_faint_offscreen_and_behind_camera_gaussians():
    means = torch.tensor([[0.0, 0, 2], [0, 0, 2], [5.0, 0, 2], [0, 0, -2]], dtype=torch.float64)
    quats, scales = torch.tensor([[1.0, 0, 0, 0]] * 4, dtype=torch.float64), torch.full((4, 3), -3.0,
                                                                                        dtype=torch.float64)
    opac = torch.tensor([0.5, 1e-3, 0.5, 0.5], dtype=torch.float64)
    views, Ks = cameras(32, 32)
    m2, con, _, valid = brute.project(means, quats, scales, views[:1], Ks[:1], 32, 32)
    radii = reference.screen_radii(m2, con, opac, valid, 32, 32)
    assert radii[0, 0].min() > 0 and torch.all(radii[0, 1:] == 0)
