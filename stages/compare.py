"""Table I of the run with its intervals: every variant against the full model (paired over seeds), the model
against the baselines (object-cluster bootstrap), simulated rates (Wilson) and McNemar tests, in one file."""

from __future__ import annotations

import json
import logging

from pipeline.core import atomic, tables
from pipeline.core.cli import stage_params
from pipeline.steps.compare import table1

log = logging.getLogger("grasplat.compare")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("compare", __doc__, argv, shared=("variants", "simulate"))
    section = params["compare"]
    if section.reference not in params["variants"]:
        raise SystemExit(f"compare failed: compare.reference {section.reference!r} is not one of the variants "
                         f"({', '.join(params['variants'])})")
    try:
        predictions = {v: tables.read_table(section.predictions_dir / f"{v}.parquet").to_pylist()
                       for v in params["variants"]}
        trials = tables.read_table(section.trials_file).to_pylist()
    except FileNotFoundError as exc:
        raise SystemExit(f"compare failed: missing input {exc} (run dvc repro evaluate simulate first)") from None
    result = table1(predictions, trials, section.reference, params["simulate"].baselines_from, section.resamples)
    atomic.write_text(section.out_file, json.dumps(result, indent=2, sort_keys=True) + "\n")
    for line in result["sentences"]:
        log.info("%s", line)


if __name__ == "__main__":
    main()
