import math

import pytest
import torch

from benchmarks import gsplat_peer
from benchmarks.bench_rasterizer import shell_scene
from pipeline.splat.constants import ALPHA_MAX, ALPHA_MIN, T_MIN
from pipeline.splat.render import render

torch_impl = pytest.importorskip("gsplat.cuda._torch_impl")


def _screen(count: int, size: int, seed: int = 0) -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(seed)
    means2d = torch.rand(1, count, 2, generator=g) * size
    radii = (torch.rand(1, count, 2, generator=g) * 12).int()
    radii[0, : count // 8] = 0
    depths = torch.rand(1, count, generator=g)
    a, c = 0.02 + 0.2 * torch.rand(count, generator=g), 0.02 + 0.2 * torch.rand(count, generator=g)
    b = (torch.rand(count, generator=g) - 0.5) * torch.sqrt(a * c)
    return means2d, radii, depths, torch.stack([a, b, c], -1)[None], 0.05 + 0.95 * torch.rand(1, count, generator=g)


def test_tile_intersections_equal_gsplats_own_loop():
    means2d, radii, depths, _, _ = _screen(60, 64)
    shipped = torch_impl._isect_tiles(means2d, radii, depths, 16, 4, 4)
    ported = gsplat_peer.isect_tiles(means2d, radii, depths, 16, 4, 4)
    for a, b in zip(shipped, ported, strict=True):
        torch.testing.assert_close(a.long(), b.long(), rtol=0, atol=0)


def _cuda_kernel_by_hand(trans, means2d, conics, opacities, size, offsets, flatten_ids):
    """RasterizeToIndices3DGS.cu's per-pixel loop, one pixel at a time."""
    pairs, ends = [], offsets.reshape(-1).tolist()[1:] + [len(flatten_ids)]
    for pix in range(size * size):
        y, x = divmod(pix, size)
        tile = (y // 16) * (size // 16) + x // 16
        t = float(trans[0, y, x])
        for g in flatten_ids[int(offsets.reshape(-1)[tile]):ends[tile]].tolist():
            (mx, my), (a, b, c) = means2d[0, g].tolist(), conics[0, g].tolist()
            dx, dy = mx - x - 0.5, my - y - 0.5
            sigma = 0.5 * (a * dx * dx + c * dy * dy) + b * dx * dy
            alpha = min(ALPHA_MAX, float(opacities[0, g]) * math.exp(-sigma))
            if sigma < 0 or alpha < ALPHA_MIN:
                continue
            if t * (1 - alpha) <= T_MIN:
                break
            pairs.append((g, pix))
            t *= 1 - alpha
    return pairs


def test_composited_pairs_follow_the_cuda_kernel_pixel_by_pixel():
    size = 32
    means2d, radii, depths, conics, opacities = _screen(80, size, seed=1)
    _, keys, flatten_ids = gsplat_peer.isect_tiles(means2d, radii, depths, 16, 2, 2)
    offsets = torch_impl._isect_offset_encode(keys, 1, 2, 2)
    trans = 0.5 + 0.5 * torch.rand(1, size, size, generator=torch.Generator().manual_seed(2))
    gauss, pixels, images = gsplat_peer.rasterize_to_indices_in_range(0, 100, trans, means2d, conics, opacities,
                                                                      size, size, 16, offsets, flatten_ids)
    expected = _cuda_kernel_by_hand(trans, means2d, conics, opacities, size, offsets, flatten_ids)
    assert len(expected) > 200 and (images == 0).all()
    assert list(zip(gauss.tolist(), pixels.tolist(), strict=True)) == expected


def test_packed_exclusive_product_and_its_gradient():
    g = torch.Generator().manual_seed(3)
    counts = torch.tensor([3, 0, 5, 1, 4])
    inputs = (0.2 + 0.8 * torch.rand(int(counts.sum()), generator=g, dtype=torch.float64)).requires_grad_()
    weights = torch.rand(len(inputs), generator=g, dtype=torch.float64)
    info = gsplat_peer.pack_info(torch.repeat_interleave(torch.arange(5), counts), 5)
    torch.testing.assert_close(info, torch.stack([torch.cumsum(counts, 0) - counts, counts], -1))
    ported = gsplat_peer.ExclusiveProdCPU.exclusive_prod_forward(*info.unbind(-1), inputs.detach())
    expected = torch.cat([torch.cumprod(torch.cat([torch.ones(1, dtype=torch.float64), chunk[:-1]]), 0)
                          for chunk in inputs.split(counts.tolist()) if len(chunk)])
    torch.testing.assert_close(ported, expected.detach())
    (expected * weights).sum().backward()
    grad = gsplat_peer.ExclusiveProdCPU.exclusive_prod_backward(*info.unbind(-1), inputs.detach(), ported, weights)
    torch.testing.assert_close(grad, inputs.grad)


def test_the_peer_renders_and_differentiates_as_the_kernel_does():
    import gsplat.rendering

    params, view, K = shell_scene(800, 48)
    original = gsplat.rendering.isect_tiles
    with gsplat_peer.cpu_ports():
        out, alpha = gsplat_peer.render(*params, view, K, 48, 48)
        (out.sum() + alpha.sum()).backward()
    assert gsplat.rendering.isect_tiles is original
    peer_grads = [p.grad for p in params]
    for p in params:
        p.grad = None
    ours = render(*params, view, K, 48, 48, backend="cpu")
    (ours.rgb.sum() + ours.depth.sum() + ours.alpha.sum()).backward()
    assert alpha.max() > 0.5
    torch.testing.assert_close(out[..., :3], ours.rgb, rtol=0, atol=1e-5)
    torch.testing.assert_close(alpha, ours.alpha, rtol=0, atol=1e-5)
    for peer, p in zip(peer_grads, params, strict=True):
        assert (peer - p.grad).norm() <= 1e-3 * p.grad.norm()
