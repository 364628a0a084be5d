import numpy as np
import trimesh

from pipeline.grasp.handparts import hand_parts
from pipeline.grasp.quality import MIN_OPPOSITION, antipodal_cos, assess
from pipeline.grasp.surface import ObjectSurface


def test_antipodal_cos_on_hand_built_contacts():
    x = np.array([1.0, 0.0, 0.0])
    assert antipodal_cos(-0.05 * x, -x, 0.05 * x, x) == 1.0  # squeezing across a box
    assert antipodal_cos(np.zeros(3), -x, np.array([0.05, 0.0, 0.06]), x) < MIN_OPPOSITION  # just outside the cone
    assert antipodal_cos(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.05 * x, x) < MIN_OPPOSITION  # top and side


def test_far_hand_fails_with_reasons(open_hand):
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    q = assess(open_hand.v_template + [0.5, 0.0, 0.0], hand_parts(open_hand), ObjectSurface(box.vertices, box.faces),
               -1.0)
    assert not q.passed and "thumb not in contact" in q.reason and q.contact_count == 0


def test_penetrating_hand_is_measured(open_hand):
    box = trimesh.creation.box((0.3, 0.3, 0.3))
    q = assess(open_hand.v_template, hand_parts(open_hand), ObjectSurface(box.vertices, box.faces), -1.0)
    assert q.max_penetration > 0.02 and "penetration" in q.reason


def test_surface_signed_distance_and_gradient():
    import torch

    box = trimesh.creation.box((0.1, 0.1, 0.1))
    surface = ObjectSurface(box.vertices, box.faces)
    pts = torch.tensor([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]], dtype=torch.float64, requires_grad=True)
    dist, normal = surface.signed_distance(pts)
    np.testing.assert_allclose(dist.detach().numpy(), [0.05, -0.05], atol=1e-6)
    dist.sum().backward()
    np.testing.assert_allclose(pts.grad[0].numpy(), [1.0, 0.0, 0.0], atol=1e-6)
