"""The report: one self-contained HTML page of the run (dataset, gallery, hand model, training curves, Table I
next to the paper's, simulation outcomes); prints where it is."""

from __future__ import annotations

import errno
import json
import logging
from pathlib import Path

from pipeline.core import atomic
from pipeline.core.cli import failure, open_stage, run
from pipeline.hand import load_hand
from pipeline.report.inputs import load_run
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol
from pipeline.steps.report import TURNTABLE_FRAMES, report_html

log = logging.getLogger("grasplat.report")
SECTIONS = ("hand", "synthesize", "ingest", "render", "fit_objects", "fit_hand", "collision", "variants", "train",
            "evaluate", "simulate", "compare", "shards")


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("report", __doc__, argv, shared=SECTIONS)
    params, section, sim = stage.params, stage.section, stage.params["simulate"]
    dirs = {"tables": params["ingest"].out_dir, "synth": params["synthesize"].report_dir,
            "renders": params["render"].out_dir, "splats": params["fit_objects"].out_dir,
            "hand": params["fit_hand"].out_dir, "collision": params["collision"].out_dir,
            "predictions": params["evaluate"].predictions_dir, "trials": sim.out_dir}
    run = load_run(dirs, list(params["variants"]), params["evaluate"].metrics_dir, sim.metrics_file,
                   params["train"].live_dir, params["compare"].out_file, params["train"].zeroshot_family)
    if not run.objects:
        missing = FileNotFoundError(errno.ENOENT, "no objects table", str(dirs["tables"] / "objects.parquet"))
        raise failure("report", missing)
    sheet_dirs = [dirs["splats"], *sorted((params["shards"].dir / "fit_objects").glob("shard-*"))]
    hand = load_hand(params["hand"].model, cache=params["hand"].cache_npz)
    study = Path(section.study_table1) if section.study_table1 else None
    html = report_html(run, hand, dirs["hand"], [d / "side_by_side" for d in sheet_dirs], Path.cwd(),
                       sim.baselines_from, section.snapshots, stage.settings(Physics, "simulate"),
                       stage.settings(Protocol, "simulate"), section.backend, section.gallery_objects,
                       json.loads(study.read_text()) if study and study.is_file() else None,
                       turntable=TURNTABLE_FRAMES)
    atomic.write_text(section.out_file, html)
    log.info("report: %d objects, %d trials, %.1f MB", len(run.objects), len(run.trials), len(html) / 1e6)
    print(f"Report: {section.out_file.resolve()}")


if __name__ == "__main__":
    run(main, "report")
