"""Grasp trials in MuJoCo: the dataset's grasps and every variant's (and the baselines') predictions, with the
MANO-capsule and the SoftHand-like hands (and Menagerie's Shadow and Allegro hands, given a menagerie root);
writes the trials table and grasp accuracy per variant, hand, split."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pyarrow as pa

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.hand import HandAssetError, load_hand
from pipeline.sim.hands import HANDS
from pipeline.sim.runner import from_predictions, ground_truth
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol
from pipeline.steps.simulate import accuracy, robot_root, saved_scenes, simulate

log = logging.getLogger("grasplat.simulate")
OUTPUTS = {"trials.parquet", "mjcf"}  # the stage's output set in simulate.out_dir (mjcf/ on request)


def write_trials(out_dir: Path, trials: pa.Table, scenes: list[tuple[str, str, dict]]) -> None:
    """The trials table and the requested MJCF scenes, swapped into out_dir as one set."""
    with atomic.output_set(out_dir, OUTPUTS) as out:
        tables.write_table(trials, out / "trials.parquet")
        for name, xml, files in scenes:
            for rel, data in files.items():
                atomic.write_bytes(out / "mjcf" / rel, data)
            atomic.write_text(out / "mjcf" / name, xml)
    for name, _, _ in scenes:
        log.info("scene for the viewer: python -m mujoco.viewer --mjcf=%s", out_dir / "mjcf" / name)


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("simulate", __doc__, argv, shared=("hand", "variants"), choices={"simulate.hands": HANDS})
    params, section, hand_params, base = stage.params, stage.section, stage.params["hand"], Path.cwd()
    tried = section.variants or list(params["variants"])
    unknown = [v for v in tried + [section.baselines_from] if v not in params["variants"]]
    if unknown or section.baselines_from not in tried:
        raise SystemExit(f"simulate failed: simulate.variants {tried} and baselines_from "
                         f"{section.baselines_from!r} must name variants of params.yaml, baselines_from among "
                         f"them (variants: {', '.join(params['variants'])})")
    with stage.failing(ValueError):
        menagerie = robot_root(section.hands, section.menagerie_root)
        atomic.check_own_folder(section.out_dir, OUTPUTS)
    with stage.failing(FileNotFoundError, HandAssetError):
        asset = load_hand(hand_params.model, cache=hand_params.cache_npz)
        objects = tables.read_table(section.tables_dir / "objects.parquet")
        grasps = tables.read_table(section.tables_dir / "grasps.parquet")
        views = tables.read_table(section.renders_dir / "views.parquet")
        collision = tables.read_table(section.collision_dir / "collision.parquet")
        predictions = {v: tables.read_table(section.predictions_dir / f"{v}.parquet") for v in tried}
    evaluated = {r["grasp_id"]: r["split"] for t in predictions.values() for r in t.select(["grasp_id", "split"])
                 .to_pylist()}
    tests = ground_truth(grasps, evaluated)
    for variant, table in predictions.items():
        tests += from_predictions(table, grasps, views, ("model",))
        if variant == section.baselines_from:  # the baselines once, from the variant's first seed
            tests += from_predictions(table, grasps, views, ("mean", "retrieval"), first_seed_only=True)
    physics, protocol = stage.settings(Physics), stage.settings(Protocol)
    with stage.failing(ValueError):
        scenes = saved_scenes(section.save_mjcf, tests, objects, collision, asset, physics, protocol, base)
    trials = simulate(objects, collision, tests, asset, physics, protocol, base, tuple(section.hands),
                      workers=section.workers, menagerie_root=menagerie)
    write_trials(section.out_dir, trials, scenes)
    result = accuracy(trials)
    atomic.write_text(section.metrics_file, json.dumps(result, indent=2, sort_keys=True) + "\n")
    for key, value in result.items():
        if not key.endswith(("/train", "/all")) or key.startswith("ground_truth"):
            log.info("%s: contact rule %.0f%%, hold rule %.0f%% of %d", key, 100 * value["contact_rate"],
                     100 * value["hold_rate"], value["trials"])


if __name__ == "__main__":
    run(main, "simulate")
