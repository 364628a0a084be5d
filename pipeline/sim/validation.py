"""Simulated trials as a check in grasp synthesis: keep only grasps the MANO-capsule hand holds (GraspXL kept
only grasps that lifted their object in simulation)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from pipeline.grasp.synthesize import Try
from pipeline.grasp.target import GraspObject
from pipeline.hand.asset import HandAsset
from pipeline.sim.collision import DecompositionSettings, decompose
from pipeline.sim.runner import GraspToTest, MeshDepth, TrialRunner
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol


@dataclass(frozen=True)
class TrialCheck:
    """Per object, a synthesis validator (picklable, so synthesis can fan out): None when the try's grasp
    passes rule ("hold" or "contact") with the MANO-capsule hand, else the trial's failure."""

    asset: HandAsset
    physics: Physics = Physics()
    protocol: Protocol = Protocol()
    collision: DecompositionSettings = DecompositionSettings()
    rule: str = "hold"
    cache: Path | None = None  # where decompositions are kept for the collision stage to reuse

    def __call__(self, obj: GraspObject) -> Callable[[Try], str | None]:
        runner = TrialRunner(self.asset, self.physics, self.protocol)
        mesh = trimesh.Trimesh(obj.surface.vertices, obj.surface.faces, process=False)
        parts, depth = decompose(mesh, self.collision, self.cache).parts, MeshDepth(mesh)

        def check(t: Try) -> str | None:
            g = GraspToTest("synthesis", "synthesis", -1, obj.object_id, obj.object_id, "", np.asarray(t.grasp.rot),
                            np.asarray(t.grasp.pose) - self.asset.hands_mean, np.zeros(10), np.asarray(t.grasp.trans))
            r = runner.trial(g, parts, depth)
            ok = r.hold_success if self.rule == "hold" else r.contact_success
            return None if ok else f"simulated trial failed ({r.failure or 'hold'})"
        return check
