"""Simulated trials as a check in grasp synthesis: keep only grasps the MANO-capsule hand holds (GraspXL kept
only grasps that lifted their object in simulation)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import trimesh

from pipeline.grasp.dataset import GraspObject
from pipeline.grasp.synthesize import Try
from pipeline.hand.asset import HandAsset
from pipeline.sim.collision import DecompositionSettings, decompose
from pipeline.sim.dataset import GraspToTest, MeshDepth, TrialRunner
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol


def trial_validator(asset: HandAsset, physics: Physics = Physics(), protocol: Protocol = Protocol(),
                    collision: DecompositionSettings = DecompositionSettings(),
                    rule: str = "hold") -> Callable[[GraspObject], Callable[[Try], str | None]]:
    """Per object, a synthesis validator: None when the try's grasp passes rule ("hold" or "contact") with the
    MANO-capsule hand, else the trial's failure."""
    runner = TrialRunner(asset, physics, protocol)

    def for_object(obj: GraspObject) -> Callable[[Try], str | None]:
        mesh = trimesh.Trimesh(obj.surface.vertices, obj.surface.faces, process=False)
        parts, depth = decompose(mesh, collision).parts, MeshDepth(mesh)

        def check(t: Try) -> str | None:
            g = GraspToTest("synthesis", "synthesis", obj.object_id, obj.object_id, "", np.asarray(t.grasp.rot),
                            np.asarray(t.grasp.pose) - asset.hands_mean, np.zeros(10), np.asarray(t.grasp.trans))
            r = runner.trial(g, parts, depth)
            ok = r.hold_success if rule == "hold" else r.contact_success
            return None if ok else f"simulated trial failed ({r.failure or 'hold'})"
        return check
    return for_object
