"""Fit a 3D Gaussian Splatting model to each object's rendered views; write PLYs and the splats table."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.core.shards import selection
from pipeline.splat.objects import ObjectFitSettings
from pipeline.steps.fit_objects import fit_objects, in_sets

log = logging.getLogger("grasplat.fit_objects")
OUTPUTS = {"objects", "side_by_side", "splats.parquet", "rejects.parquet"}  # one shard's output set


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("fit_objects", __doc__, argv, shared=("shards", "train"))
    params, section = stage.params, stage.section
    with stage.failing(FileNotFoundError, ValueError):
        atomic.check_own_folder(section.out_dir, OUTPUTS)
        objects = tables.read_table(section.tables_dir / "objects.parquet")
        views = tables.read_table(section.renders_dir / "views.parquet")
        only = selection(objects.column("object_id").to_pylist(), section.only, section.shard,
                         params["shards"].count, "fit_objects.only")
        grasped = set(tables.read_table(section.tables_dir / "grasps.parquet").column("object_id").to_pylist())
        picked = set(in_sets(objects.to_pylist(), tuple(section.splits), params["train"].zeroshot_family)) & grasped
        if not picked & set(section.only or picked):
            raise ValueError(f"fit_objects.splits {section.splits} and fit_objects.only {section.only} select no "
                             "object of the objects table that has a grasp")
    with atomic.output_set(section.out_dir, OUTPUTS) as staging:
        splats, rejects = fit_objects(objects, views, stage.settings(ObjectFitSettings), staging, Path.cwd(),
                                      only=only, workers=section.workers, splits=tuple(section.splits),
                                      final_dir=section.out_dir, zeroshot_family=params["train"].zeroshot_family,
                                      grasped=grasped)
        tables.write_table(splats, staging / "splats.parquet")
        tables.write_table(rejects, staging / "rejects.parquet")
    psnr = splats.column("psnr").to_pylist()
    log.info("fit_objects: %d objects fitted (held-out PSNR %s), %d rejects -> %s", splats.num_rows,
             f"{min(psnr):.2f}-{max(psnr):.2f} dB" if psnr else "n/a", rejects.num_rows, section.out_dir)


if __name__ == "__main__":
    run(main, "fit_objects")
