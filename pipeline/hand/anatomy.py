"""Joint frames, anatomical limits and a synergy pose sampler for any MANO-topology hand."""

from __future__ import annotations

import numpy as np

PARENTS = (-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14)
CHAINS = ((1, 2, 3), (4, 5, 6), (7, 8, 9), (10, 11, 12), (13, 14, 15))
FINGER_NAMES = ("index", "middle", "pinky", "ring", "thumb")
THUMB = 4

# Per joint 1..15: (flexion, abduction, twist) ranges in degrees, about the axes of joint_frames().
_FINGER_LIMITS = (((-25, 90), (-20, 20), (-10, 10)), ((0, 110), (-5, 5), (-5, 5)), ((-5, 80), (-5, 5), (-5, 5)))
_THUMB_LIMITS = (((-20, 45), (-30, 40), (-20, 30)), ((-10, 60), (-10, 10), (-10, 10)), ((-15, 85), (-5, 5), (-5, 5)))
JOINT_LIMITS_DEG = np.array([lim for chain in range(5)  # [15, 3, 2]
                             for lim in (_THUMB_LIMITS if chain == THUMB else _FINGER_LIMITS)], dtype=np.float64)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def palm_normal(joints: np.ndarray) -> np.ndarray:
    """Unit normal [3] pointing out of the palm of a right hand, from wrist, index and pinky knuckles."""
    wrist, index, pinky = joints[0], joints[1], joints[7]
    return _unit(np.cross(index - wrist, pinky - wrist))


def joint_frames(joints: np.ndarray) -> np.ndarray:
    """Rest-pose frames [15, 3, 3] of joints 1..15; rows are the flexion, abduction and twist axes."""
    normal = palm_normal(joints)
    across = _unit(joints[7] - joints[1])  # index knuckle towards pinky knuckle
    frames = np.zeros((15, 3, 3))
    for chain_id, chain in enumerate(CHAINS):
        toward = _unit(0.5 * normal + 0.8 * across) if chain_id == THUMB else normal
        for pos, j in enumerate(chain):
            child_dir = joints[chain[pos + 1]] - joints[j] if pos < 2 else joints[j] - joints[chain[pos - 1]]
            twist = _unit(child_dir)
            flex = _unit(np.cross(twist, toward))
            abd = np.cross(flex, twist)
            frames[j - 1] = np.stack([flex, abd, twist])
    return frames


def anatomical_to_axis_angle(angles: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Axis-angle pose [..., 45] from per-joint anatomical angles [..., 15, 3] in radians."""
    rotvec = np.einsum("...jk,jkl->...jl", angles, frames)
    return rotvec.reshape(*angles.shape[:-2], 45)


def axis_angle_to_anatomical(pose: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Per-joint anatomical angles [..., 15, 3] from an axis-angle pose [..., 45]."""
    rotvec = pose.reshape(*pose.shape[:-1], 15, 3)
    return np.einsum("...jl,jkl->...jk", rotvec, frames)


def sample_synergy_poses(frames: np.ndarray, count: int, seed: int) -> np.ndarray:
    """Axis-angle poses [count, 45] drawn from curl, spread and opposition synergies inside the limits."""
    rng = np.random.default_rng(seed)
    lo, hi = np.deg2rad(JOINT_LIMITS_DEG[..., 0]), np.deg2rad(JOINT_LIMITS_DEG[..., 1])
    curl = np.clip(rng.uniform(-0.05, 0.85, (count, 1)) + rng.normal(0, 0.12, (count, 5)), -0.1, 1.0)
    spread = rng.uniform(-0.6, 0.8, (count, 1))
    oppose = rng.uniform(0.0, 1.0, (count, 1))
    angles = np.zeros((count, 15, 3))
    fan = np.array([1.0, 0.0, -1.5, -0.6])  # index, middle, pinky, ring spread directions
    for chain_id, chain in enumerate(CHAINS):
        rows = [j - 1 for j in chain]
        angles[:, rows, 0] = curl[:, chain_id:chain_id + 1] * hi[rows, 0]
        if chain_id == THUMB:
            angles[:, rows[0], 1] = (oppose[:, 0] - 0.3) * hi[rows[0], 1]
            angles[:, rows[0], 2] = oppose[:, 0] * hi[rows[0], 2]
        else:
            angles[:, rows[0], 1] = spread[:, 0] * fan[chain_id] * 0.5 * hi[rows[0], 1]
    angles += rng.normal(0, np.deg2rad(3.0), angles.shape)
    return anatomical_to_axis_angle(np.clip(angles, lo, hi), frames)


def pose_pca(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean [45] and principal components [45, 45] (rows, by decreasing variance, sign-fixed) of poses [N, 45]."""
    mean = poses.mean(axis=0)
    _, _, vt = np.linalg.svd(poses - mean, full_matrices=True)
    signs = np.sign(vt[np.arange(45), np.abs(vt).argmax(axis=1)])
    return mean, vt * signs[:, None]
