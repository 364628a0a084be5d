"""Render object views, grasp views and input images off-screen, with the views table."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.core.shards import selection
from pipeline.hand import load_hand
from pipeline.render.views import RenderSettings
from pipeline.steps.render import render_dataset

log = logging.getLogger("grasplat.render")
OUTPUTS = {"images.parquet", "views.parquet", "hand_poses.parquet", "rejects.parquet", "sheets"}  # one shard's set


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("render", __doc__, argv, shared=("hand", "shards"))
    section, hand_params, out = stage.section, stage.params["hand"], stage.section.out_dir
    with stage.failing(FileNotFoundError, ValueError):
        atomic.check_own_folder(out, OUTPUTS)
        hand = load_hand(hand_params.model, cache=hand_params.cache_npz)
        inputs = {name: tables.read_table(section.tables_dir / f"{name}.parquet")
                  for name in ("objects", "grasps", "sequences")}
        only = selection(inputs["objects"].column("object_id").to_pylist(), section.only, section.shard,
                         stage.params["shards"].count, "render.only")
    with atomic.output_set(out, OUTPUTS) as staging:
        views, poses, rejects = render_dataset(inputs["objects"], inputs["grasps"], inputs["sequences"], hand,
                                               stage.settings(RenderSettings), staging, Path.cwd(), only=only,
                                               workers=section.workers, with_hand=section.shard == 0, final_dir=out)
        tables.write_table(views, staging / "views.parquet")
        tables.write_table(poses, staging / "hand_poses.parquet")
        tables.write_table(rejects, staging / "rejects.parquet")
    log.info("render: %d views of %d objects, %d rejects -> %s", views.num_rows,
             len(set(views.column("object_id").drop_null().to_pylist())), rejects.num_rows, out)


if __name__ == "__main__":
    run(main, "render")
