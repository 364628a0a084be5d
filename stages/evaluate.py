"""Evaluate a trained variant and the two baselines on the test and zero-shot sets: predictions and metrics."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.hand import load_hand
from pipeline.steps.evaluate import evaluate_variant

log = logging.getLogger("grasplat.evaluate")


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("evaluate", __doc__, argv, shared=("hand", "train"))
    section, hand_params = stage.section, stage.params["hand"]
    with stage.failing(FileNotFoundError, ValueError):
        asset = load_hand(hand_params.model, cache=hand_params.cache_npz)
        table, metrics = evaluate_variant(asset, stage.params["train"], section.variant, Path.cwd())
    tables.write_table(table, section.predictions_dir / f"{section.variant}.parquet")
    atomic.write_text(section.metrics_dir / f"{section.variant}.json",
                      json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    for key, value in metrics["results"].items():
        log.info("%s %s: MJE %.2f cm, RRE %.1f deg, translation %.2f cm over %d grasps (mean of %d seeds)",
                 section.variant, key, value["mje_cm_mean"], value["rre_deg_mean"], value["transl_cm_mean"],
                 value["grasps"], value["seeds"])


if __name__ == "__main__":
    run(main, "evaluate")
