"""Fit the face-bound hand 3DGS model to the hand views; score it and re-render grasp views from 3DGS."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

from pipeline import tables
from pipeline.hand import HandAssetError
from pipeline.handsplat.dataset import fit_hand_views, grasp_check, write_pairs
from pipeline.handsplat.fit import HandFitSettings, quick
from pipeline.handsplat.model import to_splats
from pipeline.splat.ply import write_ply
from stages._cli import hand_from_params, stage_params

log = logging.getLogger("grasplat.fit_hand")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("fit_hand", __doc__, argv, shared=("hand",))
    p, out = params["fit_hand"], Path(params["fit_hand"]["out_dir"])
    try:
        asset = hand_from_params(params["hand"])
        views = tables.read_table(Path(p["renders_dir"]) / "views.parquet")
        poses = tables.read_table(Path(p["renders_dir"]) / "hand_poses.parquet")
        grasps = tables.read_table(Path(p["tables_dir"]) / "grasps.parquet")
        splats = tables.read_table(Path(p["splats_dir"]) / "splats.parquet")
    except (FileNotFoundError, HandAssetError) as exc:
        raise SystemExit(f"fit_hand failed: missing input {exc} (run the stages before it first)") from None
    base = HandFitSettings()
    fit = dataclasses.replace(base.fit, backend=p["backend"], seed=int(p["seed"]))
    settings = quick(dataclasses.replace(base, per_face=int(p["per_face"]), sh_degree=int(p["sh_degree"]), fit=fit),
                     int(p["iterations"]))
    try:
        model, scores, pairs = fit_hand_views(asset, views, poses, settings, Path.cwd())
    except ValueError as exc:
        raise SystemExit(f"fit_hand failed: {exc}") from None
    write_ply(to_splats(model, asset), out / "hand.ply")
    tables.write_table(scores, out / "hand_fit.parquet")
    write_pairs(out / "side_by_side.png", pairs, scores.column("psnr").to_pylist())
    check, check_pairs = grasp_check(asset, model, grasps, views, splats, Path.cwd(), p["backend"])
    tables.write_table(check, out / "grasp_check.parquet")
    write_pairs(out / "grasp_check.png", check_pairs, check.column("psnr").to_pylist())
    mean = lambda t: sum(t.column("psnr").to_pylist()) / max(1, t.num_rows)  # noqa: E731
    log.info("fit_hand: %d Gaussians; held-out poses %.2f dB over %d views; grasp views from 3DGS %.2f dB over %d",
             len(model), mean(scores), scores.num_rows, mean(check), check.num_rows)


if __name__ == "__main__":
    main()
