import numpy as np
import torch

from pipeline.core.camera import look_at
from pipeline.hand import HandLayer
from pipeline.handsplat.model import bind_to_faces, faces_of
from pipeline.handsplat.scene import render_scene
from pipeline.splat.gaussians import Gaussians

D = torch.float64


def _scene(open_hand, faces_near_index: bool):
    hand = bind_to_faces(open_hand, per_face=1, sh_degree=0).double()
    if faces_near_index:  # a few faces of the index finger keep the float64 brute force small
        weights = torch.as_tensor(open_hand.weights, dtype=D)[faces_of(open_hand)]
        keep = (weights[..., 1:4].sum(-1).min(-1).values > 0.5)[hand.face_index].nonzero()[:, 0][::3]
        hand = Gaussians(face_index=hand.face_index[keep], **{n: p.data[keep] for n, p in hand.named_parameters()})
    hand.log_scales.data += 0.7  # larger splats: smooth images at a coarse resolution
    hand.opacity_logits.data[:] = -0.5
    hand.sh0.data = torch.randn(hand.sh0.shape, generator=torch.Generator().manual_seed(0), dtype=D)
    obj = Gaussians(means=torch.tensor([[0.05, 0.0, -0.02]], dtype=D), quats=torch.tensor([[1.0, 0, 0, 0]], dtype=D),
                    log_scales=torch.full((1, 3), np.log(0.01), dtype=D), opacity_logits=torch.zeros(1, dtype=D),
                    sh0=torch.ones(1, 1, 3, dtype=D), shN=torch.zeros(1, 0, 3, dtype=D))
    c2w = torch.as_tensor(look_at(np.array([0.1, -0.35, 0.25]), np.array([0.08, 0.0, 0.0])), dtype=D)
    K = torch.tensor([[14.0, 0, 8], [0, 14.0, 6], [0, 0, 1]], dtype=D)
    return hand, obj, torch.linalg.inv(c2w)[None, None], K[None, None]


def test_image_gradients_match_finite_differences_for_mano_inputs(open_hand):
    hand, obj, views, Ks = _scene(open_hand, faces_near_index=True)
    layer, faces = HandLayer(open_hand, flat_hand_mean=True, dtype=D), faces_of(open_hand)
    weights = torch.rand(1, 1, 12, 16, 3, generator=torch.Generator().manual_seed(1), dtype=D)

    def image_loss(rot, index_joint, trans):
        pose = torch.cat([index_joint, torch.zeros(1, 42, dtype=D)], 1)
        out = render_scene(hand, layer, faces, rot, pose, torch.zeros(1, 10, dtype=D), trans, [obj], None, views,
                           Ks, 16, 12, torch.ones(3, dtype=D), backend="brute")
        return (out.rgb * weights).sum() + out.alpha.sum()

    inputs = (torch.tensor([[0.1, -0.2, 0.15]], dtype=D, requires_grad=True),
              torch.tensor([[0.0, 0.1, 0.4]], dtype=D, requires_grad=True),
              torch.tensor([[0.01, 0.0, 0.02]], dtype=D, requires_grad=True))
    assert torch.autograd.gradcheck(image_loss, inputs, eps=1e-6, atol=1e-5, rtol=1e-3)
    grads = torch.autograd.grad(image_loss(*inputs), inputs)
    assert all(g.abs().sum() > 0 for g in grads)  # global rotation, the finger joint and translation all matter


def test_the_cpu_kernel_renders_the_same_scene_and_the_hand_moves(open_hand):
    hand, obj, views, Ks = _scene(open_hand, faces_near_index=False)
    layer, faces = HandLayer(open_hand, flat_hand_mean=True, dtype=D), faces_of(open_hand)
    rot, betas = torch.zeros(2, 3, dtype=D), torch.zeros(2, 10, dtype=D)
    pose = torch.zeros(2, 45, dtype=D)
    pose[1, 2] = 1.0  # bend the index finger in the second scene
    args = (hand, layer, faces, rot, pose, betas, torch.zeros(2, 3, dtype=D), [obj], None, views.expand(2, -1, -1, -1),
            Ks.expand(2, -1, -1, -1), 16, 12, torch.ones(3, dtype=D))
    kernel, oracle = render_scene(*args, backend="cpu"), render_scene(*args, backend="reference")
    torch.testing.assert_close(kernel.rgb, oracle.rgb, atol=1e-10, rtol=0)
    assert (kernel.rgb[0] - kernel.rgb[1]).abs().max() > 0.05
    assert (kernel.hand_means[0] - kernel.hand_means[1]).norm(dim=-1).max() > 0.01
