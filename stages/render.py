"""Render object views, grasp views and input images off-screen, with the views table."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline import tables
from pipeline.hand import HandAssetError
from pipeline.render.dataset import RenderSettings, render_dataset
from stages._cli import hand_from_params, shard_objects, stage_params

log = logging.getLogger("grasplat.render")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("render", __doc__, argv, shared=("hand", "shards"))
    p, hand_p = params["render"], params["hand"]
    src, out = Path(p["tables_dir"]), Path(p["out_dir"])
    try:
        hand = hand_from_params(hand_p)
        inputs = {name: tables.read_table(src / f"{name}.parquet") for name in ("objects", "grasps", "sequences")}
    except (FileNotFoundError, HandAssetError) as exc:
        raise SystemExit(f"render failed: {exc}") from None
    settings = RenderSettings(size=p["size"], fov_deg=p["fov_deg"], object_views=p["object_views"],
                              heldout_every=p["heldout_every"], grasp_views=p["grasp_views"],
                              input_views=p["input_views"],
                              hand_poses=p["hand_poses"], hand_views=p["hand_views"],
                              supersample=p["supersample"])
    only = shard_objects(inputs["objects"].column("object_id").to_pylist(), list(p["only"]), p["shard"],
                         params["shards"])
    views, poses, rejects = render_dataset(inputs["objects"], inputs["grasps"], inputs["sequences"], hand, settings,
                                           out, Path.cwd(), only=only, workers=int(p["workers"]),
                                           with_hand=int(p["shard"]) == 0)
    tables.write_table(views, out / "views.parquet")
    tables.write_table(poses, out / "hand_poses.parquet")
    tables.write_table(rejects, out / "rejects.parquet")
    log.info("render: %d views of %d objects, %d rejects -> %s", views.num_rows,
             len(set(views.column("object_id").drop_null().to_pylist())), rejects.num_rows, out)


if __name__ == "__main__":
    main()
