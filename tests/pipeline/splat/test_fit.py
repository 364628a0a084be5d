import pytest
import torch
import trimesh

from pipeline.splat.fit import FitDiverged, FitSettings, Views, evaluate, fit
from pipeline.splat.gaussians import surface_init
from pipeline.splat.render import render
from tests.pipeline.splat.scenes import cameras


def _target_views(model, width=24, height=20):
    views, Ks = cameras(width, height, torch.float32)
    views[:, 2, 3] += 0.3  # the sphere sits at the origin, 0.3 m in front of the first camera
    with torch.no_grad():
        out = render(model.means, model.quats, model.log_scales, model.opacity_logits, model.sh, views, Ks, width,
                     height, torch.ones(3))
    return Views(images=out.rgb.clamp(0, 1), viewmats=views, Ks=Ks)


def test_fitting_recovers_rendered_views():
    sphere = trimesh.creation.icosphere(2, radius=0.05)
    truth = surface_init(sphere, 300, sh_degree=0, opacity=0.9, seed=1)
    truth.sh0.data = torch.randn(truth.sh0.shape, generator=torch.Generator().manual_seed(0))
    views = _target_views(truth)
    model = surface_init(sphere, 300, sh_degree=0, seed=2)
    s = FitSettings(iterations=150, lr_sh0=2e-2)
    before = evaluate(model, views, s)[1].mean()
    losses = fit(model, views, s, scene_scale=0.3)
    after = evaluate(model, views, s)[1].mean()
    assert after > before + 3 and losses[-1] < losses[0]


def test_non_finite_loss_raises():
    model = surface_init(trimesh.creation.icosphere(1, radius=0.05), 50, sh_degree=0)
    views = _target_views(model)
    model.sh0.data[0] = float("nan")
    with pytest.raises(FitDiverged, match="loss is nan at step 0"):
        fit(model, views, FitSettings(iterations=5), scene_scale=0.3)
