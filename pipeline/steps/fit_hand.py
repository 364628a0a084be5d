"""The fit_hand stage's work: fit the bound hand model, score it, and re-render grasp views from 3DGS."""

from __future__ import annotations

import itertools
import logging
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch

from pipeline.core import tables
from pipeline.core.preview import write_side_by_side
from pipeline.core.views import load_views
from pipeline.hand import HandAsset, HandLayer
from pipeline.handsplat.fit import HandFitSettings, fit_hand
from pipeline.handsplat.model import faces_of
from pipeline.handsplat.scene import render_scene
from pipeline.splat.gaussians import Gaussians
from pipeline.splat.losses import psnr, ssim
from pipeline.splat.ply import PlyError, read_ply

log = logging.getLogger("grasplat.fit_hand")


def fit_hand_views(asset: HandAsset, views: pa.Table, poses: pa.Table, s: HandFitSettings,
                   base: Path) -> tuple[Gaussians, pa.Table, list]:
    """Fit the hand model to the hand views; returns it, the hand_fit table and held-out image pairs."""
    rows = sorted((r for r in views.to_pylist() if r["kind"] == "hand"), key=lambda r: r["view_id"])
    model, scores, pairs = fit_hand(asset, rows, poses.to_pylist(), s, base)
    return model, tables.build_table(tables.HAND_FIT, tables.rows_to_columns(tables.HAND_FIT, scores)), pairs


def _t(row: dict, key: str) -> torch.Tensor:
    return torch.as_tensor(np.asarray(row[key], np.float32))[None]


@torch.no_grad()
def grasp_check(asset: HandAsset, hand: Gaussians, grasps: pa.Table, views: pa.Table, splats: pa.Table,
                base: Path, backend: str = "auto") -> tuple[pa.Table, list]:
    """Each grasp view re-rendered from the hand model posed by its grasp and the object's fitted model,
    scored against the render stage's image; returns the grasp_check table and a few image pairs."""
    layer, faces = HandLayer(asset), faces_of(asset)  # the grasps table's convention: pose minus hands_mean
    models = {}
    for row in splats.to_pylist():
        try:
            models[row["object_id"]] = Gaussians.from_splats(read_ply(base / row["ply_path"]))
        except (PlyError, OSError) as exc:
            log.warning("grasp check skips %s: %s", row["object_id"], exc)
    by_grasp = {g["sequence_id"]: g for g in grasps.to_pylist()}
    rows, pairs = [], []
    grasp_views = sorted((r for r in views.to_pylist() if r["kind"] == "grasp" and r["object_id"] in models),
                         key=lambda r: r["view_id"])
    for _, run in itertools.groupby(grasp_views, key=lambda r: r["grasp_id"]):
        run = list(run)
        targets, _ = load_views(run, base)  # a grasp's views in one read of their row groups
        g = by_grasp[run[0]["grasp_id"]]
        with torch.no_grad():  # the grasp's views as one batch of cameras: each camera's image is as if alone
            out = render_scene(hand, layer, faces, _t(g, "hand_rot"), _t(g, "hand_pose"), _t(g, "betas"),
                               _t(g, "hand_trans"), [models[run[0]["object_id"]]], None, targets.viewmats[None],
                               targets.Ks[None], *targets.size, torch.ones(3), backend)
        for k, r in enumerate(run):
            one = slice(k, k + 1)
            rgb, target = out.rgb[0][one].clamp(0, 1), targets.images[one]
            rows.append({"view_id": r["view_id"], "object_id": r["object_id"], "grasp_id": r["grasp_id"],
                         "psnr": float(psnr(rgb, target)[0]), "ssim": float(ssim(rgb, target)[0])})
            if len(pairs) < 4 and r["view_id"].endswith("-00"):
                pairs.append((target[0].numpy(), rgb[0].numpy()))
    return tables.build_table(tables.GRASP_CHECK, tables.rows_to_columns(tables.GRASP_CHECK, rows)), pairs


def write_pairs(path: Path, pairs: list, scores: list[float]) -> None:
    """A side-by-side PNG captioned with the mean PSNR (nothing when there are no pairs)."""
    if pairs:
        write_side_by_side(path, pairs, float(np.mean(scores)))
