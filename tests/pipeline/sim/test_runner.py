import numpy as np
import pyarrow as pa
import torch
from scipy.spatial.transform import Rotation

from pipeline.core.camera import look_at
from pipeline.core.rotations import axis_angle_to_matrix, matrix_to_axis_angle
from pipeline.hand.frames import to_camera
from pipeline.sim.runner import from_predictions


def _inputs(seeds: list[int]):
    """A grasp (object frame), its input camera, and its prediction by two methods and several seeds: the
    ground truth moved into the camera frame, each seed's translation shifted by seed mm."""
    wrist, trans = np.array([0.09, 0.0, 0.02]), np.array([0.05, -0.01, 0.03])
    rot = Rotation.from_rotvec([0.3, -0.2, 0.9])
    grasp = {"sequence_id": "g", "wrist": wrist.tolist(), "hand_trans": trans.tolist(), "betas": [0.0] * 10}
    c2o = look_at(np.array([0.3, -0.2, 0.25]), np.zeros(3))
    views = [{"grasp_id": "g", "kind": "input", "camera_to_world": c2o.reshape(-1).tolist()}]
    t = lambda a: torch.as_tensor(np.asarray(a, np.float64))[None]  # noqa: E731
    r_cam, t_cam = to_camera(axis_angle_to_matrix(t(rot.as_rotvec())), t(trans), t(wrist - trans), t(c2o))
    rows = [{"variant": "full", "method": method, "seed": seed, "grasp_id": "g", "object_id": "o", "split": "test",
             "pred_global_orient": matrix_to_axis_angle(r_cam)[0].tolist(),
             "pred_transl": (t_cam[0] + 0.001 * seed).tolist(), "pred_hand_pose": [0.1] * 45}
            for method in ("model", "mean") for seed in seeds]
    return pa.Table.from_pylist(rows), pa.Table.from_pylist([grasp]), pa.Table.from_pylist(views), rot, trans


def test_a_prediction_in_the_input_camera_comes_back_as_the_grasp_in_the_object_frame():
    predictions, grasps, views, rot, trans = _inputs([0])
    (test,) = from_predictions(predictions, grasps, views, ("model",))
    assert (test.method, test.seed, test.split) == ("model", 0, "test")
    np.testing.assert_allclose(test.hand_rot, rot.as_rotvec(), atol=1e-9)
    np.testing.assert_allclose(test.hand_trans, trans, atol=1e-9)


def test_first_seed_only_keeps_the_lowest_seed_and_no_rows_give_no_tests():
    predictions, grasps, views, _, _ = _inputs([2, 1, 3])
    assert sorted(t.seed for t in from_predictions(predictions, grasps, views, ("model", "mean"))) == [1, 1, 2, 2, 3, 3]
    assert [t.seed for t in from_predictions(predictions, grasps, views, ("mean",), first_seed_only=True)] == [1]
    assert from_predictions(predictions.slice(0, 0), grasps, views, ("model",), first_seed_only=True) == []
