"""The report: one self-contained HTML page of the run (dataset, gallery, hand model, training curves, Table I
next to the paper's, simulation outcomes); prints where it is."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline import atomic
from pipeline.report.build import report_html
from pipeline.report.inputs import load_run
from stages._cli import hand_from_params, stage_params
from stages.simulate import settings_from

log = logging.getLogger("grasplat.report")
SECTIONS = ("hand", "synthesize", "ingest", "render", "fit_objects", "fit_hand", "collision", "train", "evaluate",
            "simulate", "shards")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("report", __doc__, argv, shared=SECTIONS)
    p, sim = params["report"], params["simulate"]
    dirs = {"tables": params["ingest"]["out_dir"], "synth": params["synthesize"]["report_dir"],
            "renders": params["render"]["out_dir"], "splats": params["fit_objects"]["out_dir"],
            "hand": params["fit_hand"]["out_dir"], "collision": params["collision"]["out_dir"],
            "predictions": params["evaluate"]["predictions_dir"], "trials": sim["out_dir"]}
    dirs = {k: Path(v) for k, v in dirs.items()}
    run = load_run(dirs, list(sim["variants"]), Path(params["evaluate"]["metrics_dir"]), Path(sim["metrics_file"]),
                   Path(params["train"]["live_dir"]))
    if not run.objects:
        raise SystemExit(f"report failed: no objects table in {dirs['tables']} (run the pipeline first)")
    physics, protocol = settings_from(sim)
    sheet_dirs = [dirs["splats"], *sorted((Path(params["shards"]["dir"]) / "fit_objects").glob("shard-*"))]
    html = report_html(run, hand_from_params(params["hand"]), dirs["hand"], [d / "side_by_side" for d in sheet_dirs],
                       Path.cwd(), sim["baselines_from"], int(p["snapshots"]), physics, protocol, p["backend"],
                       int(p["gallery_objects"]))
    out = Path(p["out_file"])
    atomic.write_text(out, html)
    log.info("report: %d objects, %d trials, %.1f MB", len(run.objects), len(run.trials), len(html) / 1e6)
    print(f"Report: {out.resolve()}")


if __name__ == "__main__":
    main()
