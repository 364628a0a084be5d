"""Training and evaluating a named variant end to end: data, backbone choice, feature cache, baselines."""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch
from torch import Tensor

from pipeline.core import tables
from pipeline.core.progress import track
from pipeline.core.rotations import matrix_to_axis_angle
from pipeline.core.sets import sets_of
from pipeline.hand import HandAsset, HandLayer
from pipeline.hand.frames import to_camera, to_object
from pipeline.handsplat.model import from_splats
from pipeline.model.backbone import BackboneChoice, build_backbone
from pipeline.model.data import Examples, load_examples
from pipeline.model.feature_cache import cached_features
from pipeline.model.head import HeadConfig
from pipeline.model.metrics import (
    mean_joint_error_cm,
    nearest_neighbours,
    procrustes_mje_cm,
    project_to_rotation,
    root_aligned_mje_cm,
    rotation_error_deg,
    translation_error_cm,
)
from pipeline.model.regressor import GraspRegressor, Prediction
from pipeline.model.splits import first_objects
from pipeline.splat.gaussians import Gaussians
from pipeline.splat.ply import read_ply

FAMILY = re.compile(r"^([a-z]+)_\d{3}$")  # generated objects: <family>_<NNN>


@dataclass(frozen=True)
class Split:
    """Example indices of the training, validation, test and zero-shot sets."""

    train: list[int]
    val: list[int]
    test: list[int]
    zeroshot: list[int]


def split_examples(e: Examples, grasps: pa.Table, zeroshot_family: str, train_objects: int = 0) -> Split:
    """Train/val/test by the objects' split, zero-shot by set_of; with train_objects, training keeps only the
    first that many training objects (first_objects)."""
    split_of = {g["sequence_id"]: g["split"] for g in grasps.to_pylist()}
    source = [split_of[g] for g in e.grasp_ids]
    sets = sets_of(source, e.object_ids, zeroshot_family)
    part = lambda name: [i for i, s in enumerate(sets) if s == name]  # noqa: E731
    train = part("train")
    if train_objects:
        kept = set(first_objects(sorted({e.object_ids[i] for i in train}), train_objects))
        train = [i for i in train if e.object_ids[i] in kept]
    return Split(train, part("val"), part("test"), part("zeroshot"))


def family_of(object_id: str) -> str:
    """The shape family of a generated object (box_003 -> box); other objects are "other"."""
    match = FAMILY.match(object_id)
    return match[1] if match else "other"


def build_model(e: Examples, train: list[int], backbone: str, checkpoint: str | None, stride: int,
                head: HeadConfig = HeadConfig(), seed: int = 0, denoiser: str | None = None,
                start: Prediction | None = None) -> tuple[GraspRegressor, BackboneChoice]:
    """The regressor with the backbone of kind backbone (pipeline.model.backbone), initialised from seed, with
    translation statistics of the training examples; with start (one grasp, e.g. mean_grasp's), its untrained head
    outputs that grasp's rotations."""
    torch.manual_seed(seed)
    net, choice = build_backbone(backbone, checkpoint, stride, denoiser)
    t = e.transl[train]
    model = GraspRegressor(net, head, t.mean(0), t.std(0).clamp_min(1e-4))
    if start is not None:
        model.head.start_at(torch.cat([start.wrist_rot[:1], start.joint_rots[0]]))
    return model, choice


@torch.no_grad()
def cached_inputs(model: GraspRegressor, images: Tensor, frozen: bool, batch: int = 16,
                  cache: Path | None = None) -> Tensor:
    """Backbone features once per image when the backbone is frozen (kept in the on-disk cache folder, if any,
    for other variants and stages), else the images."""
    if not frozen:
        return images
    compute = lambda x: torch.cat([model.backbone(x[i:i + batch])  # noqa: E731
                                   for i in track(range(0, len(x), batch), "backbone features", unit="batch")])
    return cached_features(model.backbone, images, cache, compute)


def load_models(splats: pa.Table, hand_ply: Path, asset: HandAsset, base: Path) -> tuple[Gaussians, dict]:
    """The fitted hand model and every fitted object model, for the photometric loss."""
    hand = from_splats(read_ply(hand_ply), asset, str(hand_ply))
    objects = {r["object_id"]: Gaussians.from_splats(read_ply(base / r["ply_path"])) for r in splats.to_pylist()}
    return hand.requires_grad_(False), {k: v.requires_grad_(False) for k, v in objects.items()}


@torch.no_grad()
def predict(model: GraspRegressor, inputs: Tensor, frozen: bool) -> tuple[Prediction, float]:
    """Predictions for all inputs and the median seconds per image (one image at a time)."""
    model.eval()
    times, preds = [], []
    for i in range(len(inputs)):
        start = time.perf_counter()
        x = inputs[i:i + 1]
        preds.append(model.from_features(x) if frozen else model(x))
        times.append(time.perf_counter() - start)
    cat = lambda name: torch.cat([getattr(p, name) for p in preds])  # noqa: E731
    return Prediction(*(cat(n) for n in ("wrist_rot", "joint_rots", "transl", "transl_norm", "joints2d"))), float(
        np.median(times))


def mean_grasp(e: Examples, train: list[int], layer: HandLayer, count: int) -> Prediction:
    """The training-set mean grasp (chordal means of rotations, mean translation), repeated count times."""
    joints = layer.full_pose(e.hand_pose[train])
    wrist = project_to_rotation(e.wrist_rot[train].mean(0))
    joint_rots = project_to_rotation(joints.mean(0))
    transl = e.transl[train].mean(0)
    rep = lambda t: t.expand(count, *t.shape).clone()  # noqa: E731
    return Prediction(rep(wrist), rep(joint_rots), rep(transl), torch.zeros(count, 3), torch.zeros(count, 21, 2))


def retrieval(e: Examples, train: list[int], query: list[int], feats: Tensor, layer: HandLayer) -> Prediction:
    """Each query takes the grasp of the training image nearest by mean-pooled backbone feature."""
    pooled = feats.mean((1, 2))
    nn_idx = torch.as_tensor(train)[nearest_neighbours(pooled[train], pooled[query])]
    joints = layer.full_pose(e.hand_pose[nn_idx])
    return Prediction(e.wrist_rot[nn_idx], joints, e.transl[nn_idx], torch.zeros(len(query), 3),
                      torch.zeros(len(query), 21, 2))


@torch.no_grad()
def nearest_grasp_errors(e: Examples, index: list[int], pred_joints: Tensor, pred_rot: Tensor,
                         layer: HandLayer) -> tuple[Tensor, Tensor]:
    """Per predicted grasp, the MJE (cm) and wrist-rotation error (deg) to the nearest ground-truth grasp of the
    same object, each moved into the prediction's input camera: a plausible other grasp is not an error."""
    mje, rre = torch.empty(len(index)), torch.empty(len(index))
    for k, i in enumerate(index):
        same = [j for j in range(len(e)) if e.object_ids[j] == e.object_ids[i]]
        rot, transl = to_object(e.wrist_rot[same], e.transl[same], e.wrist_offset[same], e.cam_to_object[same])
        rot, transl = to_camera(rot, transl, e.wrist_offset[same], e.cam_to_object[i].expand(len(same), 4, 4))
        joints = layer(rot, e.hand_pose[same], e.betas[same], transl).joints21
        mje[k] = mean_joint_error_cm(pred_joints[k].expand_as(joints), joints).min()
        rre[k] = rotation_error_deg(pred_rot[k].expand_as(rot), rot).min()
    return mje, rre


def score_rows(method: str, variant: str, seed: int, e: Examples, index: list[int], split: str,
               prediction: Prediction, layer: HandLayer) -> list[dict]:
    """predictions-table rows of one method on one set, with per-grasp errors."""
    with torch.no_grad():
        gt = layer(e.wrist_rot[index], e.hand_pose[index], e.betas[index], e.transl[index]).joints21
        pred = layer(prediction.wrist_rot, prediction.joint_rots, e.betas[index], prediction.transl).joints21
    errors = {"mje_cm": mean_joint_error_cm(pred, gt), "rre_deg": rotation_error_deg(prediction.wrist_rot,
                                                                                      e.wrist_rot[index]),
              "transl_cm": translation_error_cm(prediction.transl, e.transl[index]),
              "root_mje_cm": root_aligned_mje_cm(pred, gt), "pa_mje_cm": procrustes_mje_cm(pred, gt)}
    errors["nearest_mje_cm"], errors["nearest_rre_deg"] = nearest_grasp_errors(e, index, pred, prediction.wrist_rot,
                                                                               layer)
    pose = (matrix_to_axis_angle(prediction.joint_rots).reshape(-1, 45) - layer.hands_mean).numpy()
    rows = []
    for k, i in enumerate(index):
        rows.append({"method": method, "variant": variant, "seed": seed, "grasp_id": e.grasp_ids[i],
                     "object_id": e.object_ids[i], "family": family_of(e.object_ids[i]), "split": split,
                     "pred_global_orient": matrix_to_axis_angle(prediction.wrist_rot[k]).numpy(),
                     "gt_global_orient": matrix_to_axis_angle(e.wrist_rot[i]).numpy(), "pred_hand_pose": pose[k],
                     "gt_hand_pose": e.hand_pose[i].numpy(), "pred_transl": prediction.transl[k].numpy(),
                     "gt_transl": e.transl[i].numpy(), "pred_joints": pred[k].reshape(-1).numpy(),
                     "gt_joints": gt[k].reshape(-1).numpy(), **{name: float(v[k]) for name, v in errors.items()}})
    return rows


ERRORS = ("mje_cm", "rre_deg", "transl_cm", "root_mje_cm", "pa_mje_cm", "nearest_mje_cm", "nearest_rre_deg")


def summary(rows: list[dict], by: tuple[str, ...] = ("method", "split")) -> dict:
    """Mean of every error (ERRORS) and the grasp count per group of rows (keys joined by '/')."""
    out: dict = {}
    for r in rows:
        out.setdefault("/".join(str(r[k]) for k in by), []).append(r)
    return {key: {"grasps": len(v), **{name: float(np.mean([r[name] for r in v])) for name in ERRORS}}
            for key, v in sorted(out.items())}


def predictions_table(rows: list[dict]) -> pa.Table:
    return tables.build_table(tables.PREDICTIONS, tables.rows_to_columns(tables.PREDICTIONS, rows))


def examples_from_tables(tables_dir: Path, renders_dir: Path, size: int, base: Path,
                         kinds: tuple[str, ...] = ("input",)) -> tuple[Examples, pa.Table]:
    grasps = tables.read_table(tables_dir / "grasps.parquet")
    return load_examples(grasps, tables.read_table(renders_dir / "views.parquet"), size, base, kinds), grasps
