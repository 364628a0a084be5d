"""The grasp frame of a sequence."""

from __future__ import annotations

import numpy as np


def grasp_frame(object_trans: np.ndarray, threshold: float) -> int | None:
    """First frame whose object height exceeds the start height by threshold metres, or None."""
    rise = object_trans[:, 2] - object_trans[0, 2]
    hits = np.flatnonzero(rise >= threshold)
    return int(hits[0]) if len(hits) else None
