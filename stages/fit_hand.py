"""Fit the face-bound hand 3DGS model to the hand views; score it and re-render grasp views from 3DGS."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.hand import HandAssetError, load_hand
from pipeline.handsplat.fit import HandFitSettings
from pipeline.handsplat.model import to_splats
from pipeline.splat.ply import write_ply
from pipeline.steps.fit_hand import fit_hand_views, grasp_check, write_pairs

log = logging.getLogger("grasplat.fit_hand")
OUTPUTS = {"hand.ply", "hand_fit.parquet", "side_by_side.png", "grasp_check.parquet", "grasp_check.png"}


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("fit_hand", __doc__, argv, shared=("hand",))
    section, hand_params = stage.section, stage.params["hand"]
    with stage.failing(FileNotFoundError, HandAssetError):
        asset = load_hand(hand_params.model, cache=hand_params.cache_npz)
        views = tables.read_table(section.renders_dir / "views.parquet")
        poses = tables.read_table(section.renders_dir / "hand_poses.parquet")
        grasps = tables.read_table(section.tables_dir / "grasps.parquet")
        splats = tables.read_table(section.splats_dir / "splats.parquet")
    with stage.failing(ValueError):
        atomic.check_own_folder(section.out_dir, OUTPUTS)
        model, scores, pairs = fit_hand_views(asset, views, poses, stage.settings(HandFitSettings), Path.cwd())
    check, check_pairs = grasp_check(asset, model, grasps, views, splats, Path.cwd(), section.backend)
    with atomic.output_set(section.out_dir, OUTPUTS) as out:
        write_ply(to_splats(model, asset), out / "hand.ply")
        tables.write_table(scores, out / "hand_fit.parquet")
        write_pairs(out / "side_by_side.png", pairs, scores.column("psnr").to_pylist())
        tables.write_table(check, out / "grasp_check.parquet")
        write_pairs(out / "grasp_check.png", check_pairs, check.column("psnr").to_pylist())
    mean = lambda t: sum(t.column("psnr").to_pylist()) / max(1, t.num_rows)  # noqa: E731
    log.info("fit_hand: %d Gaussians; held-out poses %.2f dB over %d views; grasp views from 3DGS %.2f dB over %d",
             len(model), mean(scores), scores.num_rows, mean(check), check.num_rows)


if __name__ == "__main__":
    run(main, "fit_hand")
