from pathlib import Path

import pytest
import torch

from pipeline.splat import brute, cpu, reference
from pipeline.splat.render import render
from pipeline.splat.sh import sh_colors
from tests.pipeline.splat.scenes import cameras, scene


def _outputs(params, views, Ks, width, height, backend):
    params = [t.clone().requires_grad_() for t in params]
    bg = torch.tensor([0.1, 0.2, 0.3], dtype=params[0].dtype)
    out = render(*params, views, Ks, width, height, bg, backend=backend)
    weights = torch.linspace(0.2, 1.0, 3, dtype=params[0].dtype)
    loss = (out.rgb * weights).sum() + 0.7 * out.alpha.sum() + 0.3 * (out.depth * out.alpha).sum()
    if not loss.requires_grad:  # an empty scene: nothing to differentiate
        return out, [None] * len(params)
    return out, torch.autograd.grad(loss, params, allow_unused=True)


def _edge_cases():
    means, quats, scales, logits, sh = scene(40, seed=7)
    behind = means * torch.tensor([1, 1, -1.0], dtype=means.dtype)
    offscreen = means + torch.tensor([0.9, -0.5, 0.0], dtype=means.dtype)
    flat = scales.clone()
    flat[::2, 0] = -30.0
    yield "random", [means, quats, scales, logits, sh], 40, 24
    yield "behind the camera", [torch.cat([means[:20], behind[20:]]), quats, scales, logits, sh], 40, 24
    yield "partly off-screen", [offscreen, quats, scales, logits, sh], 40, 24
    yield "degenerate scales", [means, quats, flat, logits, sh], 40, 24
    yield "zero opacity", [means, quats, scales, torch.cat([logits[:20], torch.full_like(logits[20:], -40)]),
                           sh], 40, 24
    yield "single pixel", [means, quats, scales, logits, sh], 1, 1
    yield "empty scene", [t[:0] for t in (means, quats, scales, logits, sh)], 40, 24
    yield "uneven tiles", [means, quats, scales + 1.0, logits, sh], 37, 19


@pytest.mark.parametrize("case", list(_edge_cases()), ids=lambda c: c[0])
def test_kernel_matches_reference_and_brute_force(case):
    _, params, width, height = case
    views, Ks = cameras(width, height)
    kernel, kernel_grads = _outputs(params, views, Ks, width, height, "cpu")
    for oracle in ("reference", "brute"):
        out, grads = _outputs(params, views, Ks, width, height, oracle)
        for a, b in ((kernel.rgb, out.rgb), (kernel.alpha, out.alpha), (kernel.depth, out.depth)):
            torch.testing.assert_close(a, b, atol=1e-10, rtol=0)
        for a, b in zip(kernel_grads, grads, strict=True):
            if b is not None and b.numel() and b.abs().sum() > 0:
                assert (a - b).norm() / b.norm() < 1e-8


@pytest.mark.parametrize("case", list(_edge_cases())[:4], ids=lambda c: c[0])
def test_float32_kernel_matches_the_float64_oracle(case):
    _, params, width, height = case
    views, Ks = cameras(width, height)
    oracle, oracle_grads = _outputs(params, views, Ks, width, height, "brute")
    kernel, kernel_grads = _outputs([t.float() for t in params], views.float(), Ks.float(), width, height, "cpu")
    torch.testing.assert_close(kernel.rgb.double(), oracle.rgb, atol=1e-5, rtol=0)
    torch.testing.assert_close(kernel.alpha.double(), oracle.alpha, atol=1e-5, rtol=0)
    for a, b in zip(kernel_grads, oracle_grads, strict=True):
        if b.abs().sum() > 0:
            assert (a.double() - b).norm() / b.norm() < 1e-4


@pytest.mark.parametrize("case", list(_edge_cases()), ids=lambda c: c[0])
def test_fused_projection_matches_the_torch_projection(case):
    _, params, width, height = case
    views, Ks = cameras(width, height)
    weights = [torch.rand(shape, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
               for shape in ((2, len(params[0]), 2), (2, len(params[0]), 3), (2, len(params[0])))]
    results = []
    for project in (cpu.project, brute.project):
        inputs = [t.clone().requires_grad_() for t in params[:3]]
        out = project(*inputs, views, Ks, width, height)
        loss = sum((w * o).sum() for w, o in zip(weights, out[:3], strict=True))
        results.append((out, torch.autograd.grad(loss, inputs) if loss.requires_grad else ()))
    (fused, fused_grads), (oracle, oracle_grads) = results
    assert torch.equal(fused[3], oracle[3])
    for a, b in zip(fused[:3], oracle[:3], strict=True):
        torch.testing.assert_close(a, b, atol=0, rtol=1e-12)
    for a, b in zip(fused_grads, oracle_grads, strict=True):
        assert (a - b).norm() <= 1e-12 * b.norm()


def test_fused_projection_gradients_match_finite_differences_and_cameras_with_gradients_fall_back():
    params = [t.requires_grad_() for t in scene(6, seed=5)[:3]]
    views, Ks = cameras(20, 16)
    assert torch.autograd.gradcheck(lambda *p: cpu.project(*p, views, Ks, 20, 16)[:3], params)
    moving = views.clone().requires_grad_()
    cpu.project(*params, moving, Ks, 20, 16)[0].sum().backward()
    assert moving.grad is not None and moving.grad.abs().sum() > 0


@pytest.mark.parametrize("coeffs", [4, 9, 16])
def test_fused_sh_colours_match_the_torch_ones_and_finite_differences(coeffs):
    means, *_, sh = scene(30, seed=coeffs, sh_coeffs=coeffs)
    sh[:5] = -2.0  # colours clamped at 0, whose gradient stops there as clamp_min's does
    views, _ = cameras(8, 8)
    results = []
    for shading in (cpu.sh_colors, sh_colors):
        inputs = [sh.clone().requires_grad_(), means.clone().requires_grad_()]
        out = shading(*inputs, views)
        weights = torch.linspace(-1.0, 2.0, out.numel(), dtype=out.dtype).reshape(out.shape)
        results.append((out, torch.autograd.grad((out * weights).sum(), inputs)))
    (fused, fused_grads), (oracle, oracle_grads) = results
    assert (fused == 0).any()
    torch.testing.assert_close(fused, oracle, atol=1e-14, rtol=0)
    for a, b in zip(fused_grads, oracle_grads, strict=True):
        assert (a - b).norm() <= 1e-12 * b.norm()
    assert torch.autograd.gradcheck(lambda *p: cpu.sh_colors(*p, views), [sh[5:].clone().requires_grad_(),
                                                                           means[5:].clone().requires_grad_()])
    single = [t.float() for t in (sh, means, views)]
    torch.testing.assert_close(cpu.sh_colors(*single), sh_colors(*single), atol=2e-6, rtol=0)


def test_fused_sh_leaves_degree_zero_and_cameras_with_gradients_to_torch():
    means, *_, sh = scene(6, seed=2, sh_coeffs=16)
    moving = cameras(8, 8)[0].requires_grad_()
    cpu.sh_colors(sh, means, moving).sum().backward()
    assert moving.grad is not None and moving.grad.abs().sum() > 0
    torch.testing.assert_close(cpu.sh_colors(sh[:, :1], means, moving), sh_colors(sh[:, :1], means, moving))


def test_kernel_gradients_match_finite_differences():
    params = [t.requires_grad_() for t in scene(4, seed=11)]
    views, Ks = cameras(12, 10)

    def loss(*args):
        out = render(*args, views, Ks, 12, 10, backend="cpu")
        return out.rgb.sum(-1) + out.alpha[..., 0]

    assert torch.autograd.gradcheck(loss, params, eps=1e-6, atol=1e-5)


def _pairs(params, views, Ks, width, height) -> list[int]:
    means, quats, scales, logits, sh = (t.detach() for t in params)
    means2d, conics, depths, valid = cpu.project(means, quats, scales, views, Ks, width, height)
    opacity = torch.sigmoid(logits)
    colors = torch.cat([sh_colors(sh, means, views), depths[..., None]], -1)
    radii = reference.screen_radii(means2d, conics, opacity, valid, width, height)
    return torch.ops.grasplat_splat.rasterize_pairs(
        means2d.contiguous(), conics.contiguous(), colors.contiguous(), opacity.expand(len(views), -1).contiguous(),
        depths.contiguous(), radii.to(means.dtype).contiguous(), width, height).tolist()


def test_kernel_results_do_not_depend_on_the_thread_count():
    params, views, Ks = scene(3000, seed=9, sh_coeffs=16, dtype=torch.float32), *cameras(80, 72, torch.float32)
    threads = torch.get_num_threads()
    results = []
    try:
        for count in (1, 3):
            torch.set_num_threads(count)
            out, grads = _outputs(params, views, Ks, 80, 72, "cpu")
            results.append([out.rgb, out.alpha, out.depth, *grads])
    finally:
        torch.set_num_threads(threads)
    assert all(torch.equal(a, b) for a, b in zip(*results, strict=True))


def test_culling_evaluates_little_more_than_what_composites():
    params, views, Ks = scene(2000, seed=3, dtype=torch.float32), *cameras(96, 80, torch.float32)
    visited, evaluated, composited = _pairs(params, views, Ks, 96, 80)
    assert visited > 4 * evaluated and composited <= evaluated <= 3 * composited, (visited, evaluated, composited)


def test_unknown_backend_is_named():
    with pytest.raises(ValueError, match="unknown rasteriser backend 'vulkan'"):
        render(*scene(1, 0), *cameras(4, 4), 4, 4, backend="vulkan")


def test_the_build_folder_holds_the_sources_and_is_named_by_them_and_the_torch_it_builds_against(tmp_path,
                                                                                              monkeypatch):
    monkeypatch.setenv("TORCH_EXTENSIONS_DIR", str(tmp_path / "builds"))
    folder = cpu.build_folder()
    assert folder.parent == tmp_path / "builds"
    assert all((folder / source.name).read_bytes() == source.read_bytes() for source in cpu.SOURCES)
    assert cpu.build_folder() == folder
    link = tmp_path / "linked-site-packages"  # the same torch reached through a symlink, as from a symlinked .venv
    link.symlink_to(Path(torch.__file__).parent.parent)
    monkeypatch.setattr(torch, "__file__", str(link / "torch" / "__init__.py"))
    other_path = cpu.build_folder()
    assert other_path != folder  # its compile command names other header paths: a folder of its own
    monkeypatch.setattr(torch, "__version__", torch.__version__ + "+another")
    assert cpu.build_folder() not in (folder, other_path)
