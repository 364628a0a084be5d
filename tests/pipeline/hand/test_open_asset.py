from collections import Counter

import numpy as np
import trimesh

from pipeline.hand import anatomy
from pipeline.hand.asset import MANO_PARENTS
from pipeline.hand.open_asset import TIP_VERTICES, generate_open_asset


def _edges(faces: np.ndarray) -> Counter:
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return Counter(map(tuple, e))


def test_counts_and_topology_match_mano(open_hand):
    assert open_hand.v_template.shape == (778, 3) and open_hand.faces.shape == (1538, 3)
    counts = _edges(open_hand.faces)
    boundary = [e for e, c in counts.items() if c == 1]
    assert set(counts.values()) == {1, 2} and len(boundary) == 16
    mesh = trimesh.Trimesh(open_hand.v_template, open_hand.faces, process=False)
    assert mesh.is_winding_consistent and mesh.euler_number == 1 and mesh.volume > 0
    loop = trimesh.graph.connected_components(boundary)
    assert len(loop) == 1 and len(loop[0]) == 16  # one wrist hole


def test_skeleton_weights_and_regressor(open_hand):
    assert tuple(open_hand.parents) == MANO_PARENTS
    np.testing.assert_allclose(open_hand.weights.sum(axis=1), 1.0, atol=1e-12)
    assert open_hand.weights.min() >= 0
    np.testing.assert_allclose(open_hand.J_regressor.sum(axis=1), 1.0, atol=1e-12)
    assert open_hand.shapedirs.shape == (778, 3, 10) and open_hand.posedirs.shape == (778, 3, 135)
    assert (np.linalg.norm(open_hand.shapedirs, axis=(0, 1)) > 5e-3).all()  # every shape direction moves the hand


def test_fingertips_sit_at_mano_tip_indices(open_hand):
    assert tuple(open_hand.tip_vertices) == TIP_VERTICES
    v, w = open_hand.v_template, open_hand.weights
    for tip, distal in zip(TIP_VERTICES, (15, 3, 6, 12, 9), strict=True):  # thumb, index, middle, ring, pinky
        digit = np.flatnonzero(w[:, distal] > 0.5)
        reach = np.linalg.norm(v[digit] - open_hand.rest_joints()[distal], axis=1)
        assert tip == digit[reach.argmax()]


def test_looks_like_a_right_hand(open_hand):
    v, j = open_hand.v_template, open_hand.rest_joints()
    tips = v[open_hand.tip_vertices]
    length = np.linalg.norm(tips[2] - j[0])
    assert 0.16 < length < 0.21  # wrist to middle fingertip of an adult hand
    assert (tips[1:, 0] < j[0, 0] - 0.1).all()  # fingers point along -x
    assert tips[0, 2] > tips[1, 2] > tips[2, 2] > tips[3, 2] > tips[4, 2]  # thumb, index ... pinky along -z
    assert np.linalg.norm(tips[2] - j[0]) > np.linalg.norm(tips[4] - j[0])  # middle finger reaches further
    assert anatomy.palm_normal(j)[1] < -0.9  # palm faces -y
    mesh = trimesh.Trimesh(v, open_hand.faces, process=False)
    assert np.percentile(np.degrees(mesh.face_adjacency_angles), 95) < 40  # a smooth surface, not boxes


def test_pose_space(open_hand):
    comps = open_hand.hands_components
    np.testing.assert_allclose(comps @ comps.T, np.eye(45), atol=1e-10)
    angles = np.degrees(anatomy.axis_angle_to_anatomical(open_hand.hands_mean, anatomy.joint_frames(
        open_hand.rest_joints())))
    limits = anatomy.JOINT_LIMITS_DEG
    assert ((angles >= limits[..., 0] - 1e-6) & (angles <= limits[..., 1] + 1e-6)).all()
    assert angles[:12, 0].mean() > 10  # the mean pose is a relaxed, slightly curled hand


def test_generation_is_deterministic_and_matches_the_cache(open_hand):
    assert generate_open_asset().checksum() == open_hand.checksum()
