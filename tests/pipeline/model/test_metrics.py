import math

import torch

from pipeline.core.rotations import axis_angle_to_matrix
from pipeline.model.metrics import (
    mean_joint_error_cm,
    nearest_neighbours,
    project_to_rotation,
    rotation_error_deg,
    translation_error_cm,
)


def test_rotation_error_of_known_rotations():
    eye = torch.eye(3).expand(3, 3, 3)
    rots = axis_angle_to_matrix(torch.tensor([[0, 0, math.pi / 2], [math.pi, 0, 0], [0.0, 0, 0]]))
    torch.testing.assert_close(rotation_error_deg(rots, eye), torch.tensor([90.0, 180.0, 0.0]), atol=1e-3, rtol=0)


def test_joint_and_translation_errors_by_hand():
    gt = torch.zeros(1, 21, 3)
    pred = gt.clone()
    pred[0, :, 0] = 0.03  # every joint 3 cm off
    pred[0, 0] = torch.tensor([0.0, 0.04, 0.03])  # the wrist 5 cm off
    assert math.isclose(mean_joint_error_cm(pred, gt).item(), (20 * 3 + 5) / 21, rel_tol=1e-5)
    assert math.isclose(translation_error_cm(torch.tensor([[0.03, 0.04, 0.0]]), torch.zeros(1, 3)).item(), 5.0,
                        rel_tol=1e-5)


def test_chordal_mean_and_retrieval():
    rots = axis_angle_to_matrix(torch.tensor([[0, 0, 0.2], [0, 0, -0.2]]))
    torch.testing.assert_close(project_to_rotation(rots.mean(0)), torch.eye(3), atol=1e-6, rtol=0)
    train = torch.tensor([[1.0, 0], [0, 1.0], [1.0, 1.0]])
    assert nearest_neighbours(train, torch.tensor([[0.1, 2.0], [3.0, 2.9]])).tolist() == [1, 2]
