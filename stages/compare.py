"""Table I of the run with its intervals: every variant against the full model (paired over seeds), the model
against the baselines (object-cluster bootstrap), simulated rates (Wilson) and McNemar tests, and the learning
curves of variants trained on nested subsets of the training objects, in one file."""

from __future__ import annotations

import dataclasses
import json
import logging

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.model.splits import training_object_count
from pipeline.steps.compare import learning_curves, table1, table_rows

log = logging.getLogger("grasplat.compare")


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("compare", __doc__, argv, shared=("variants", "simulate", "train"))
    params, section = stage.params, stage.section
    variants = params["variants"]
    if section.reference not in variants or variants[section.reference].train_objects:
        raise SystemExit(f"compare failed: compare.reference {section.reference!r} is not one of the variants "
                         f"trained on every training object ({', '.join(variants)})")
    with stage.failing(FileNotFoundError):
        predictions = {v: tables.read_table(section.predictions_dir / f"{v}.parquet").to_pylist() for v in variants}
        trials = tables.read_table(section.trials_file).to_pylist()
        grasps = tables.read_table(params["train"].tables_dir / "grasps.parquet")
    counts = {v: training_object_count(grasps, params["train"].zeroshot_family, c.train_objects)
              for v, c in variants.items()}
    every = {v: rows for v, rows in predictions.items() if not variants[v].train_objects}
    result = table1(every, trials, section.reference, params["simulate"].baselines_from, section.resamples)
    configs = {v: dataclasses.replace(c, train_objects=0) for v, c in variants.items()}
    result["learning_curves"] = learning_curves(predictions, configs, counts, section.resamples)
    atomic.write_text(section.out_file, json.dumps(result, indent=2, sort_keys=True) + "\n")
    rows = table_rows(result, every, params["simulate"].baselines_from)
    stale = {p.name for p in section.rows_dir.glob("*.json")} if section.rows_dir.is_dir() else set()
    with atomic.output_set(section.rows_dir, stale | {f"{name}.json" for name in rows}) as staging:
        for name, row in rows.items():
            atomic.write_text(staging / f"{name}.json", json.dumps(row, indent=2) + "\n")
    for line in result["sentences"]:
        log.info("%s", line)


if __name__ == "__main__":
    run(main, "compare")
