"""Camera conventions shared by every stage.

Cameras are stored as camera-to-world 4x4 matrices in the OpenCV convention: +x right, +y down,
+z forward (the viewing direction), pixel centres at integer + 0.5.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

INPUT_FOV_DEG = 40.0  # vertical field of view of the canonical input camera
INPUT_DISTANCE_M = 0.4  # the input camera's distance to the object (farther only for objects that would not fit)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def look_at(eye: np.ndarray, target: np.ndarray, up: tuple = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera-to-world [4, 4] (OpenCV) at eye looking at target, image 'up' towards up."""
    up = np.asarray(up, dtype=np.float64)
    forward = _unit(target - eye)
    if abs(forward @ _unit(up)) > 0.999:
        up = np.array([0.0, 1.0, 0.0])
    right = _unit(np.cross(forward, up))
    down = np.cross(forward, right)
    c2w = np.eye(4)
    c2w[:3, :3] = np.stack([right, down, forward], axis=1)
    c2w[:3, 3] = eye
    return c2w


def bounding_radius(points: np.ndarray) -> float:
    """Half the diagonal of the axis-aligned bounding box of points [N, 3]."""
    return 0.5 * float(np.linalg.norm(np.ptp(points, axis=0)))


def distance_for_fov(radius: float, fov_deg: float, fill: float = 0.6) -> float:
    """Camera distance at which a sphere of radius spans fill of the image height."""
    return radius / (fill * np.tan(np.deg2rad(fov_deg) / 2))


def canonical_input_camera(center: np.ndarray, hand_start: np.ndarray, radius: float, fov_deg: float = 40.0,
                           offset: float = 0.35) -> np.ndarray:
    """Camera-to-world [4, 4] looking at the object, from the side the hand comes from, so that the
    hand enters the image from the bottom right (the view of a humanoid's head for its right hand).

    The eye sits behind the hand's approach path, shifted up and to the left of it by offset times
    the viewing distance; seen from there, the path runs from the image centre to the bottom right.
    The distance is fixed (INPUT_DISTANCE_M), as a head camera's is, so an object's size in the image
    tells its size and depth; an object too large to fit at that distance is seen from where it fills 90%.
    """
    approach = _unit(hand_start - center)  # from the object towards where the hand starts
    right, down = look_at(center + approach, center)[:3, :2].T
    distance = max(INPUT_DISTANCE_M, distance_for_fov(radius, fov_deg, fill=0.9))
    eye = center + distance * (approach - offset * (right + down))
    forward = _unit(center - eye)
    right = _unit(right - (right @ forward) * forward)  # keep the roll of the offset frame
    c2w = np.eye(4)
    c2w[:3, :3] = np.stack([right, np.cross(forward, right), forward], axis=1)
    c2w[:3, 3] = eye
    return c2w


def jitter_camera(c2w: np.ndarray, center: np.ndarray, rng: np.random.Generator, max_deg: float = 20.0,
                  roll_deg: float = 10.0, distance_scale: float = 0.1) -> np.ndarray:
    """A camera [4, 4] near c2w (which looks at center): turned about center by up to max_deg, rolled about
    its axis by up to roll_deg, its distance scaled by up to 1 +- distance_scale, for augmentation."""
    turn = Rotation.from_rotvec(_unit(rng.normal(size=3)) * np.deg2rad(rng.uniform(-max_deg, max_deg)))
    roll = Rotation.from_euler("z", rng.uniform(-roll_deg, roll_deg), degrees=True)
    out = np.eye(4)
    out[:3, :3] = turn.as_matrix() @ c2w[:3, :3] @ roll.as_matrix()
    out[:3, 3] = center + turn.apply(c2w[:3, 3] - center) * (1 + rng.uniform(-distance_scale, distance_scale))
    return out


def sequence_input_camera(object_start: np.ndarray, hand_trans_start: np.ndarray, rest_wrist: np.ndarray,
                          radius: float) -> np.ndarray:
    """Canonical input camera [4, 4] of a grasp sequence: the object at frame 0, the hand entering
    from where its wrist (MANO translation + rest J0) is at frame 0."""
    start = np.asarray(hand_trans_start, np.float64) + rest_wrist
    return canonical_input_camera(np.asarray(object_start, np.float64), start, radius, INPUT_FOV_DEG)


def project(points: np.ndarray, c2w: np.ndarray, width: int, height: int, fov_deg: float) -> np.ndarray:
    """Pixel coordinates [N, 2] of world points [N, 3] for a pinhole camera with vertical field of view."""
    w2c = np.linalg.inv(c2w)
    cam = points @ w2c[:3, :3].T + w2c[:3, 3]
    f = 0.5 * height / np.tan(np.deg2rad(fov_deg) / 2)
    return np.stack([f * cam[:, 0] / cam[:, 2] + width / 2, f * cam[:, 1] / cam[:, 2] + height / 2], axis=1)


def row_cameras(rows: list[dict], scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Camera-to-world [V, 4, 4] and pixel intrinsics [V, 3, 3] of views-table rows, for images resized by scale."""
    c2w = np.asarray([r["camera_to_world"] for r in rows], np.float64).reshape(-1, 4, 4)
    Ks = np.zeros((len(rows), 3, 3))
    for K, r in zip(Ks, rows, strict=True):
        fx, fy, cx, cy = r["intrinsics"]
        K[:] = [[fx * scale, 0, cx * scale], [0, fy * scale, cy * scale], [0, 0, 1]]
    return c2w, Ks
