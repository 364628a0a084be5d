"""Named parts of a MANO-topology hand that grasp synthesis needs, derived from its arrays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.hand import anatomy
from pipeline.hand.asset import HandAsset

DIGITS = ("thumb", "index", "middle", "ring", "pinky")  # the order of tip_vertices
DIGIT_CHAINS = ((13, 14, 15), (1, 2, 3), (4, 5, 6), (10, 11, 12), (7, 8, 9))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@dataclass(frozen=True)
class HandParts:
    """Pads, digit vertex sets and the rest palm point and normal of one hand model."""

    pads: np.ndarray  # [5] vertex on each distal pad, digits in DIGITS order
    digit_vertices: tuple  # five vertex index arrays: middle and distal phalanx of each digit
    palm_point: np.ndarray  # [3] rest point on the palm's skin, below the palm centre
    palm_normal: np.ndarray  # [3] rest palm normal (out of the palm)


def hand_parts(asset: HandAsset) -> HandParts:
    """Pads, digit vertex sets and palm frame of asset, computed from its weights and rest joints."""
    v, w, j = asset.v_template, asset.weights, asset.rest_joints()
    normal = anatomy.palm_normal(j)
    across = _unit(j[7] - j[1])
    pads, digits = [], []
    for name, (_, mid, tip) in zip(DIGITS, DIGIT_CHAINS, strict=True):
        toward = _unit(0.5 * normal + 0.8 * across) if name == "thumb" else normal
        twist = _unit(j[tip] - j[mid])
        pad_dir = _unit(toward - (toward @ twist) * twist)
        distal = np.flatnonzero(w[:, tip] > 0.5)
        rel = v[distal] - j[tip]
        pads.append(int(distal[np.argmax(rel @ pad_dir + 0.3 * (rel @ twist))]))
        digits.append(np.flatnonzero(w[:, mid] + w[:, tip] > 0.5))
    center = j[[0, 1, 4, 7, 10]].mean(axis=0)
    rel = v - center
    lateral = np.linalg.norm(rel - (rel @ normal)[:, None] * normal, axis=1)
    palm = (w[:, 0] > 0.5) & (lateral < 0.015)
    return HandParts(pads=np.array(pads), digit_vertices=tuple(digits),
                     palm_point=center + normal * float((rel[palm] @ normal).max()), palm_normal=normal)
