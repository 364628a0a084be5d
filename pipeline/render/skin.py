"""The hand's appearance: a deterministic skin colouring per vertex, for any MANO-topology hand.

No DART texture can be fetched here, so the hand is coloured from its own geometry: a warm skin
tone, lighter and pinker on the palm side and on the fingertip pads, slightly darker on the back.
"""

from __future__ import annotations

import numpy as np

from pipeline.hand import anatomy
from pipeline.hand.asset import HandAsset

SKIN = np.array([0.87, 0.68, 0.58])
PALM = np.array([0.93, 0.72, 0.66])
BACK = np.array([0.80, 0.62, 0.52])


def skin_colors(asset: HandAsset) -> np.ndarray:
    """RGBA uint8 vertex colours [778, 4], from how much each rest vertex faces the palm side."""
    joints = asset.rest_joints()
    normal = anatomy.palm_normal(joints)
    v = asset.v_template
    centre = v.mean(axis=0)
    side = np.clip(((v - centre) @ normal) / (np.abs((v - centre) @ normal).max() + 1e-12), -1.0, 1.0)
    rgb = SKIN + np.clip(side, 0, 1)[:, None] * (PALM - SKIN) + np.clip(-side, 0, 1)[:, None] * (BACK - SKIN)
    return np.concatenate([np.round(rgb * 255), np.full((len(v), 1), 255)], axis=1).astype(np.uint8)
