import numpy as np

from pipeline.ingest.grasps import closed_frame, grasp_frame


def _sequence(frames: int = 60, close_until: int = 20, nudge_at: int = 8, lift_at: int = 40):
    """Fingers closing until close_until, a 9 mm nudge of the object around nudge_at, the lift from lift_at."""
    pose = np.linspace(0, 1, close_until)[:, None] * np.full(45, 0.3)
    pose = np.concatenate([pose, np.repeat(pose[-1:], frames - close_until, axis=0)])
    z = np.full(frames, 0.55)
    z[nudge_at:nudge_at + 3] += [0.004, 0.009, 0.003]
    z[lift_at:] += 0.002 * np.arange(1, frames - lift_at + 1)
    return np.stack([np.ones(frames), np.zeros(frames), z], 1), pose


def test_the_grasp_frame_waits_for_the_fingers_then_counts_the_rise_from_there():
    trans, pose = _sequence()
    assert closed_frame(pose) == 18  # 90% of the way to the peak flexion
    assert grasp_frame(trans, pose, 0.005) == 42  # not the nudge at frame 9: the lift, 5 mm above frame 18's height


def test_a_hand_that_closes_after_the_lift_starts_counts_from_its_closing_frame():
    trans, pose = _sequence(close_until=50)
    assert closed_frame(pose) == 45 and grasp_frame(trans, pose, 0.005) == 48


def test_no_rise_after_closing_is_no_grasp():
    trans, pose = _sequence(lift_at=60)
    assert grasp_frame(trans, pose, 0.005) is None
