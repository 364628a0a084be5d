import math

import torch

from pipeline.splat.densify import Densifier, DensifySettings
from pipeline.splat.gaussians import Gaussians


def _model(n=4):
    return Gaussians(means=torch.zeros(n, 3), quats=torch.tensor([[1.0, 0, 0, 0]]).repeat(n, 1),
                     log_scales=torch.log(torch.tensor([[0.001] * 3, [0.5] * 3, [0.001] * 3, [0.001] * 3])),
                     opacity_logits=torch.tensor([0.0, 0.0, 0.0, -10.0]), sh0=torch.zeros(n, 1, 3),
                     shN=torch.zeros(n, 3, 3))


def test_high_gradient_small_ones_clone_large_ones_split_faint_ones_go():
    model = _model()
    optimizer = torch.optim.Adam([{"params": [p], "name": n} for n, p in model.named_parameters()])
    sum(p.sum() for p in model.parameters()).backward()
    optimizer.step()
    d = Densifier(DensifySettings(start=1, every=1, grad_threshold=0.1), scene_scale=10.0)
    d.grad2d, d.count = torch.tensor([1.0, 1.0, 0.0, 1.0]), torch.ones(4)
    d.step(1, model, optimizer)
    # 0 cloned (2 copies), 1 split into 2 smaller, 2 kept, 3 and its clone pruned (opacity < 0.005)
    assert len(model) == 5
    scales = model.log_scales.data.exp().max(-1).values
    assert torch.isclose(scales, torch.tensor(0.5 / 1.6), rtol=1e-2).sum() == 2
    for group in optimizer.param_groups:
        p = group["params"][0]
        assert p is getattr(model, group["name"]) and optimizer.state[p]["exp_avg"].shape == p.shape


def test_opacity_reset_clamps_and_clears_moments():
    model = _model()
    optimizer = torch.optim.Adam([{"params": [p], "name": n} for n, p in model.named_parameters()])
    model.opacity_logits.sum().backward()
    optimizer.step()
    Densifier(DensifySettings(start=10, reset_every=5), 1.0).step(5, model, optimizer)
    assert torch.sigmoid(model.opacity_logits).max() <= 0.01 + 1e-6
    assert optimizer.state[model.opacity_logits]["exp_avg"].abs().sum() == 0
    faint = torch.sigmoid(model.opacity_logits[3]).item()  # already below the ceiling: kept
    assert math.isclose(faint, 1 / (1 + math.exp(10)), rel_tol=1e-2)
