import numpy as np

from pipeline.core import camera


def test_the_input_camera_keeps_its_distance_unless_the_object_would_not_fit():
    center, start = np.array([0.1, 0.2, 0.3]), np.array([0.6, 0.2, 0.5])
    for radius in (0.02, 0.08):
        c2w = camera.canonical_input_camera(center, start, radius)
        assert np.isclose(np.linalg.norm(c2w[:3, 3] - center), camera.INPUT_DISTANCE_M * np.sqrt(1 + 2 * 0.35 ** 2))
        np.testing.assert_allclose(c2w[:3, 2], (center - c2w[:3, 3]) / np.linalg.norm(center - c2w[:3, 3]))
    big = camera.canonical_input_camera(center, start, 0.5)  # too large at 0.4 m: seen where it fills 90%
    expected = camera.distance_for_fov(0.5, camera.INPUT_FOV_DEG, fill=0.9) * np.sqrt(1 + 2 * 0.35 ** 2)
    assert np.isclose(np.linalg.norm(big[:3, 3] - center), expected)


def test_jittered_cameras_look_at_the_object_from_nearby():
    c2w = camera.canonical_input_camera(np.zeros(3), np.array([0.5, 0.1, 0.2]), 0.05)
    rng = np.random.default_rng(0)
    for _ in range(20):
        out = camera.jitter_camera(c2w, np.zeros(3), rng)
        np.testing.assert_allclose(out[:3, :3] @ out[:3, :3].T, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(out[:3, :3]), 1)
        np.testing.assert_allclose(out[:3, 2], -out[:3, 3] / np.linalg.norm(out[:3, 3]), atol=1e-12)
        ratio = np.linalg.norm(out[:3, 3]) / np.linalg.norm(c2w[:3, 3])
        angle = np.degrees(np.arccos(np.clip(out[:3, 2] @ c2w[:3, 2], -1, 1)))
        assert 0.9 - 1e-9 <= ratio <= 1.1 + 1e-9 and angle <= 20 + 1e-9
