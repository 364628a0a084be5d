"""Read GraspXL- and YCB-layout inputs into the objects, sequences, grasps and rejects tables."""

from __future__ import annotations

import logging
from collections import Counter
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.hand import load_hand
from pipeline.ingest.inputs import InputLimits
from pipeline.steps.ingest import ingest

log = logging.getLogger("grasplat.ingest")
OUTPUTS = {"objects.parquet", "sequences.parquet", "grasps.parquet", "rejects.parquet"}  # the stage's output set


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("ingest", __doc__, argv, shared=("hand",))
    section, hand_params = stage.section, stage.params["hand"]
    with stage.failing(FileNotFoundError, ValueError):
        atomic.check_own_folder(section.out_dir, OUTPUTS)
        hand = load_hand(hand_params.model, cache=hand_params.cache_npz)
        result = ingest(Path(section.graspxl_root) if section.graspxl_root else None, section.graspxl_convention,
                        Path(section.ycb_root) if section.ycb_root else None, section.ycb_units, hand,
                        section.lift_threshold_m, section.test_fraction, Path.cwd(), section.val_fraction,
                        stage.settings(InputLimits))
    with atomic.output_set(section.out_dir, OUTPUTS) as out:
        for name in OUTPUTS:
            tables.write_table(getattr(result, name.removesuffix(".parquet")), out / name)
    reasons = Counter(result.rejects.column("kind").to_pylist())
    log.info("ingest: %d objects, %d sequences (%d frames), %d grasps, %d rejects %s -> %s",
             result.objects.num_rows, len(set(result.sequences.column("sequence_id").to_pylist())),
             result.sequences.num_rows, result.grasps.num_rows, result.rejects.num_rows, dict(reasons) or "",
             section.out_dir)


if __name__ == "__main__":
    run(main, "ingest")
