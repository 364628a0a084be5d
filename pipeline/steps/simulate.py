"""The simulate stage's work: the trials of every grasp to test with each hand model, one object per task over the
executor, the grasp accuracy per variant, hand and split, and MJCF scenes of chosen trials for the viewer."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path

import pyarrow as pa

from pipeline.core import meshes, tables
from pipeline.core.executor import map_ordered
from pipeline.core.stats import wilson
from pipeline.hand.asset import HandAsset
from pipeline.sim.hands import BUILT_IN, HANDS
from pipeline.sim.robots import load_spec
from pipeline.sim.runner import GraspToTest, MeshDepth, TrialRunner, load_parts, scene_xml
from pipeline.sim.scene import Physics
from pipeline.sim.trial import DIRECTIONS, FINGER_NAMES, Protocol, TrialResult


def trial_row(g: GraspToTest, hand: str, r: TrialResult) -> dict:
    """A trials-table row."""
    nan6 = [float("nan")] * len(DIRECTIONS)
    return {"variant": g.variant, "method": g.method, "seed": g.seed, "hand": hand, "grasp_id": g.grasp_id,
            "object_id": g.object_id,
            "split": g.split, "contact_success": r.contact_success, "hold_success": r.hold_success,
            "failure": r.failure, "fingers_touching": sum(r.contacts.get(f, False) for f in FINGER_NAMES),
            **{f"touch_{f}": bool(r.contacts.get(f, False)) for f in FINGER_NAMES},
            "penetration_m": r.penetration, "displacement_m": r.displacement or nan6,
            "rotation_deg": r.rotation_deg or nan6, "sim_seconds": r.sim_seconds,
            "retarget_residual_m": r.retarget_residual_m}


def trials_table(rows: list[dict]) -> pa.Table:
    return tables.build_table(tables.TRIALS, tables.rows_to_columns(tables.TRIALS, rows))


@dataclass
class TrialJob:
    """What a process's objects share: one trial runner, the hands to try and the project folder."""

    runner: TrialRunner
    hands: tuple[str, ...]
    base: Path


def trial_job(asset: HandAsset, physics: Physics, protocol: Protocol, hands: tuple[str, ...], base: Path,
              menagerie_root: Path | None) -> TrialJob:
    """A process's trial runner (its hand layer, and each Menagerie hand's rig once it is first used)."""
    return TrialJob(TrialRunner(asset, physics, protocol, menagerie_root=menagerie_root), hands, base)


def _object_task(job: TrialJob, item: tuple) -> list[dict]:
    """Every trial of one object; a scene or a trial that cannot run is recorded as a failed trial of its own
    kind (sim_error), not the end of the stage."""
    obj, collision_row, tests = item
    try:
        mesh = meshes.load_object_mesh(obj, job.base)
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
        depth, parts = MeshDepth(mesh), load_parts(collision_row, job.base)
    except Exception:  # the per-object boundary: a mesh or collision part that cannot be loaded
        return [trial_row(g, hand, TrialResult.invalid("sim_error")) for g in tests for hand in job.hands]
    return [trial_row(g, hand, _trial(job.runner, g, parts, depth, hand)) for g in tests for hand in job.hands]


def _trial(runner: TrialRunner, g: GraspToTest, parts, depth: MeshDepth, hand: str) -> TrialResult:
    try:
        return runner.trial(g, parts, depth, hand)
    except Exception:  # the per-trial boundary: MuJoCo or the hand model failing on one grasp
        return TrialResult.invalid("sim_error")


def simulate(objects: pa.Table, collision: pa.Table, tests: list[GraspToTest], asset: HandAsset, physics: Physics,
             protocol: Protocol, base: Path, hands: tuple[str, ...] = BUILT_IN, workers: int = 1,
             menagerie_root: Path | None = None) -> pa.Table:
    """The trials table of every grasp to test, with each hand (Menagerie's read from menagerie_root), whose
    object has collision parts; one object per task."""
    parts = {r["object_id"]: r for r in collision.to_pylist()}
    jobs = []
    for obj in objects.to_pylist():
        mine = [g for g in tests if g.object_id == obj["object_id"]]
        if mine and obj["object_id"] in parts:
            jobs.append((obj, parts[obj["object_id"]], mine))
    rows = map_ordered(_object_task, jobs, workers,
                       partial(trial_job, asset, physics, protocol, tuple(hands), base, menagerie_root),
                       desc="simulate", cost=lambda job: len(job[2]))  # objects with the most grasps start first
    return trials_table([r for chunk in rows for r in chunk])


def robot_root(hands: list[str], root: str) -> Path | None:
    """The Menagerie copy that the robot hands among hands are read from, each model checked (None: no robot
    hand); a ValueError names what is missing."""
    robots = [HANDS[h].robot for h in hands if HANDS[h].robot is not None]
    if robots and not root:
        raise ValueError(f"simulate.hands names {', '.join(r.name for r in robots)}, which needs "
                         "simulate.menagerie_root: a copy of mujoco_menagerie")
    for robot in robots:
        load_spec(Path(root), robot)
    return Path(root) if robots else None


def accuracy(trials: pa.Table) -> dict:
    """Grasp accuracy under both rules per method (variant/method), hand and split (and over all splits), pooled
    over seeds, with Wilson 95% intervals."""
    out: dict = {}
    for r in trials.to_pylist():
        for split in (r["split"], "all"):
            out.setdefault(f"{r['variant']}/{r['method']}/{r['hand']}/{split}", []).append(r)
    result = {}
    for key, rows in sorted(out.items()):
        contact, hold = (wilson(sum(r[k] for r in rows), len(rows)) for k in ("contact_success", "hold_success"))
        result[key] = {"trials": len(rows), "seeds": len({r["seed"] for r in rows}),
                       "contact_rate": contact.estimate, "contact_low": contact.low, "contact_high": contact.high,
                       "hold_rate": hold.estimate, "hold_low": hold.low, "hold_high": hold.high}
    return result


def saved_scenes(wanted: list[str], tests: list[GraspToTest], objects: pa.Table, collision: pa.Table,
                 asset: HandAsset, physics: Physics, protocol: Protocol, base: Path) -> list[tuple[str, str]]:
    """(file name, MJCF, {relative path: bytes} of the files it references) of each wanted trial, named
    "variant/method/grasp_id" or a bare grasp id (its ground-truth grasp), with each built-in hand."""
    runner = TrialRunner(asset, physics, protocol)
    parts = {r["object_id"]: r for r in collision.to_pylist()}
    rows = {r["object_id"]: r for r in objects.to_pylist()}
    by_key = {}
    for g in tests:  # a model's first seed
        by_key.setdefault(f"{g.variant}/{g.method}/{g.grasp_id}", g)
    out = []
    for key in wanted:
        g = by_key.get(key) or by_key.get(f"ground_truth/ground_truth/{key}")
        if g is None or g.object_id not in parts:
            some = ", ".join(sorted(by_key)[:3])
            raise ValueError(f"no trial {key!r} to save: give variant/method/grasp_id or a grasp id, one of "
                             f"{len(by_key)} such as {some}")
        visual = meshes.load_object_mesh(rows[g.object_id], base)
        for hand in BUILT_IN:
            stem = f"{g.variant}-{g.method}-{g.grasp_id}-{hand}".replace("/", "-")
            xml, files = scene_xml(runner, g, load_parts(parts[g.object_id], base), hand, visual, f"{stem}_files")
            out.append((f"{stem}.xml", xml, {f"{stem}_files/{name}": data for name, data in files.items()}))
    return out
