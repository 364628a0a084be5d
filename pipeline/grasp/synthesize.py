"""Five grasp attempts per object, retried from other approach directions until they pass, with more attempts
while fewer than the minimum have passed."""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import torch

from pipeline.grasp.init import Placement, approach_direction, place_hand
from pipeline.grasp.optimize import GraspModel, GraspSettings, optimise
from pipeline.grasp.quality import GraspQuality, assess, describe
from pipeline.grasp.sequence import GraspPose
from pipeline.grasp.surface import ObjectSurface

log = logging.getLogger("grasplat.synthesize")


@dataclass(frozen=True)
class SynthSettings:
    """How many attempts, how often each is retried, the passing grasps an object needs, the optimiser settings."""

    attempts: int = 5
    retries: int = 7  # each failed attempt is tried again this many times from other directions
    min_grasps: int = 1  # while fewer have passed, one more attempt per missing grasp, from unused directions
    candidates: int = 64  # approach directions considered before giving up
    grasp: GraspSettings = field(default_factory=GraspSettings)
    validate: Callable[["Try"], str | None] | None = None  # e.g. a physics trial: a failure reason, or None


@dataclass(frozen=True)
class Try:
    """One optimised grasp for one attempt slot."""

    attempt: int  # 1-based attempt slot
    try_index: int  # 0 for the first try of the slot
    candidate: int  # index of the approach direction
    approach: np.ndarray  # [3] from the object towards the hand
    grasp: GraspPose
    quality: GraspQuality


def placements(model: GraspModel, surface: ObjectSurface, table_z: float, count: int):
    """(candidate index, placement) for every approach direction that allows a pinch."""
    for k in range(count):
        placement = place_hand(model.pinch, model.rest_wrist, surface, approach_direction(k), k % 2 == 1, table_z)
        if placement is not None:
            yield k, placement


def _run_batch(model: GraspModel, surface: ObjectSurface, table_z: float, batch: list[tuple[int, int, Placement]],
               settings: GraspSettings, tries: dict[int, int]) -> list[Try]:
    result = optimise(model, surface, [p for _, _, p in batch], table_z, settings)
    with torch.no_grad():
        verts = model.layer(torch.as_tensor(result.rot, dtype=torch.float32),
                            torch.as_tensor(result.pose, dtype=torch.float32), None,
                            torch.as_tensor(result.trans, dtype=torch.float32)).vertices.numpy().astype(np.float64)
    out = []
    for i, (attempt, k, placement) in enumerate(batch):
        quality = assess(verts[i], model.parts, surface, table_z)
        grasp = GraspPose(rot=result.rot[i], pose=result.pose[i], trans=result.trans[i])
        out.append(Try(attempt, tries[attempt], k, placement.approach, grasp, quality))
    return out


def _validated(t: Try, validate: Callable[[Try], str | None] | None) -> Try:
    """t, failed with the validator's reason when a geometrically passing grasp does not pass it."""
    problem = validate(t) if (validate is not None and t.quality.passed) else None
    if problem is None:
        return t
    return dataclasses.replace(t, quality=dataclasses.replace(t.quality, passed=False, reason=f"validator: {problem}"))


def synthesize_grasps(model: GraspModel, surface: ObjectSurface, table_z: float, settings: SynthSettings) -> list[Try]:
    """Every try, in order; each attempt slot ends with a passing try or after its retries, and new slots open while
    fewer than min_grasps have passed and unused directions remain."""
    pending = list(range(1, settings.attempts + 1))
    tries = {a: 0 for a in pending}
    source = placements(model, surface, table_z, settings.candidates)
    done: list[Try] = []
    while pending:
        batch = []
        for attempt in pending:
            nxt = next(source, None)
            if nxt is None:
                break
            batch.append((attempt, *nxt))
        if not batch:
            break
        for t in _run_batch(model, surface, table_z, batch, settings.grasp, tries):
            t = _validated(t, settings.validate)
            done.append(t)
            tries[t.attempt] += 1
            log.debug("attempt %d try %d: %s", t.attempt, t.try_index, describe(t.quality))
            if t.quality.passed or tries[t.attempt] > settings.retries:
                pending.remove(t.attempt)
        if not pending:
            pending = _extra_slots(done, tries, settings.min_grasps)
    return done


def _extra_slots(done: list[Try], tries: dict[int, int], min_grasps: int) -> list[int]:
    """New attempt slots (registered in tries), one per passing grasp still missing to reach min_grasps."""
    missing = min_grasps - sum(t.quality.passed for t in done)
    first = max(tries) + 1
    slots = list(range(first, first + max(0, missing)))
    tries.update({a: 0 for a in slots})
    return slots


def final_tries(tries: list[Try]) -> list[Try]:
    """The last try of every attempt slot (a passing one when the slot passed)."""
    last = {}
    for t in tries:
        last[t.attempt] = t
    return [last[a] for a in sorted(last)]
