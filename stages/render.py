"""Render object views, grasp views and input images off-screen, with the views table."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import failure, run, stage_params
from pipeline.core.settings import pick
from pipeline.core.shards import selection
from pipeline.hand import HandAssetError, load_hand
from pipeline.render.views import RenderSettings
from pipeline.steps.render import render_dataset

log = logging.getLogger("grasplat.render")
OUTPUTS = {"images.parquet", "views.parquet", "hand_poses.parquet", "rejects.parquet", "sheets"}  # one shard's set


def main(argv: list[str] | None = None) -> None:
    params = stage_params("render", __doc__, argv, shared=("hand", "shards"))
    section, hand_params, out = params["render"], params["hand"], params["render"].out_dir
    try:
        atomic.check_own_folder(out, OUTPUTS)
        hand = load_hand(hand_params.model, cache=hand_params.cache_npz)
        inputs = {name: tables.read_table(section.tables_dir / f"{name}.parquet")
                  for name in ("objects", "grasps", "sequences")}
        only = selection(inputs["objects"].column("object_id").to_pylist(), section.only, section.shard,
                         params["shards"].count, "render.only")
    except (FileNotFoundError, HandAssetError, ValueError) as exc:
        raise failure("render", exc) from None
    with atomic.output_set(out, OUTPUTS) as staging:
        views, poses, rejects = render_dataset(inputs["objects"], inputs["grasps"], inputs["sequences"], hand,
                                               pick(RenderSettings, section), staging, Path.cwd(), only=only,
                                               workers=section.workers, with_hand=section.shard == 0, final_dir=out)
        tables.write_table(views, staging / "views.parquet")
        tables.write_table(poses, staging / "hand_poses.parquet")
        tables.write_table(rejects, staging / "rejects.parquet")
    log.info("render: %d views of %d objects, %d rejects -> %s", views.num_rows,
             len(set(views.column("object_id").drop_null().to_pylist())), rejects.num_rows, out)


if __name__ == "__main__":
    run(main, "render")
