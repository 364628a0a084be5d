"""Grasp trials in MuJoCo: the dataset's grasps and every variant's (and the baselines') predictions, with the
MANO-capsule and the SoftHand-like hands; writes the trials table and grasp accuracy per variant, hand, split."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from pipeline import atomic, tables
from pipeline.sim.dataset import HANDS, accuracy, from_predictions, ground_truth, saved_scenes, simulate
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol
from stages._cli import hand_from_params, stage_params

log = logging.getLogger("grasplat.simulate")


def settings_from(p: dict) -> tuple[Physics, Protocol]:
    physics = Physics(timestep=float(p["timestep"]), solver=p["solver"], cone=p["cone"], friction=float(p["friction"]),
                      torsional_friction=float(p["torsional_friction"]), condim=int(p["condim"]),
                      impratio=float(p["impratio"]), contact_timeconst=float(p["contact_timeconst"]),
                      density=float(p["density"]), kp=float(p["finger_kp"]), open_angle=float(p["open_angle"]),
                      squeeze=float(p["squeeze"]))
    protocol = Protocol(hold_time=float(p["hold_time"]), hold_force_g=float(p["hold_force_g"]),
                        max_penetration=float(p["max_penetration_m"]), min_fingers=int(p["min_fingers"]),
                        max_displacement=float(p["max_displacement_m"]), max_rotation_deg=float(p["max_rotation_deg"]))
    return physics, protocol


def main(argv: list[str] | None = None) -> None:
    params = stage_params("simulate", __doc__, argv, shared=("hand",))
    p, base = params["simulate"], Path.cwd()
    try:
        asset = hand_from_params(params["hand"])
        objects = tables.read_table(Path(p["tables_dir"]) / "objects.parquet")
        grasps = tables.read_table(Path(p["tables_dir"]) / "grasps.parquet")
        views = tables.read_table(Path(p["renders_dir"]) / "views.parquet")
        collision = tables.read_table(Path(p["collision_dir"]) / "collision.parquet")
        predictions = {v: tables.read_table(Path(p["predictions_dir"]) / f"{v}.parquet") for v in p["variants"]}
    except FileNotFoundError as exc:
        raise SystemExit(f"simulate failed: missing input {exc} (run the stages before it first)") from None
    evaluated = {r["grasp_id"]: r["split"] for t in predictions.values() for r in t.select(["grasp_id", "split"])
                 .to_pylist()}
    tests = ground_truth(grasps, evaluated)
    for variant, table in predictions.items():
        methods = ("model", "mean", "retrieval") if variant == p["baselines_from"] else ("model",)
        tests += from_predictions(table, grasps, views, methods)
    physics, protocol = settings_from(p)
    unknown = set(p["hands"]) - set(HANDS)
    if unknown:
        raise SystemExit(f"simulate failed: unknown hands {sorted(unknown)}; choose from {list(HANDS)}")
    trials = simulate(objects, collision, tests, asset, physics, protocol, base, tuple(p["hands"]),
                      workers=int(p["workers"]))
    tables.write_table(trials, Path(p["out_dir"]) / "trials.parquet")
    try:
        scenes = saved_scenes(p["save_mjcf"], tests, objects, collision, asset, physics, protocol, base)
    except ValueError as exc:
        raise SystemExit(f"simulate failed: {exc}") from None
    for name, xml, files in scenes:
        for rel, data in files.items():
            atomic.write_bytes(Path(p["out_dir"]) / "mjcf" / rel, data)
        atomic.write_text(Path(p["out_dir"]) / "mjcf" / name, xml)
        log.info("scene for the viewer: python -m mujoco.viewer --mjcf=%s", Path(p["out_dir"]) / "mjcf" / name)
    result = accuracy(trials)
    atomic.write_text(Path(p["metrics_file"]), json.dumps(result, indent=2, sort_keys=True) + "\n")
    for key, value in result.items():
        if not key.endswith(("/train", "/all")) or key.startswith("ground_truth"):
            log.info("%s: contact rule %.0f%%, hold rule %.0f%% of %d", key, 100 * value["contact_rate"],
                     100 * value["hold_rate"], value["trials"])


if __name__ == "__main__":
    main()
