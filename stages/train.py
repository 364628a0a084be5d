"""Train one named variant of the grasp regressor (MANO losses, then the photometric loss through 3DGS)."""

from __future__ import annotations

import dataclasses
import json
import logging
from contextlib import nullcontext
from pathlib import Path

from torch import Tensor

from pipeline import atomic, tables
from pipeline.hand import HandLayer
from pipeline.model.data import Examples, GraspViews, load_grasp_views
from pipeline.model.distributed import World, close_world, init_world
from pipeline.model.experiment import (build_model, cached_inputs, examples_from_tables, load_models, mean_grasp,
                                       split_examples)
from pipeline.model.losses import WEIGHTS
from pipeline.model.regressor import GraspRegressor
from pipeline.model.train import TrainSettings, save_torch, train
from pipeline.splat.gaussians import Gaussians
from stages._cli import backbone_files, hand_from_params, stage_params

log = logging.getLogger("grasplat.train")


def settings_from(p: dict) -> TrainSettings:
    weights = dict(WEIGHTS, **({} if p["pose_transl"] else {"pose": 0.0, "transl": 0.0}))
    return TrainSettings(epochs=int(p["epochs"]), batch_size=int(p["batch_size"]), lr=float(p["lr"]),
                         attention_lr=float(p["attention_lr"]),
                         weight_decay=float(p["weight_decay"]), lr_step=int(p["lr_step"]),
                         lr_gamma=float(p["lr_gamma"]), photometric=bool(p["photometric"]),
                         photometric_warmup=int(p["photometric_warmup"]),
                         render_size=int(p["render_size"]), photometric_samples=int(p["photometric_samples"]),
                         weights=weights, seed=int(p["seed"]),
                         backend=p["backend"])


def _train_ranked(world: World, model: GraspRegressor, e: Examples, inputs: Tensor, views: GraspViews | None,
                  hand: Gaussians, objects: dict[str, Gaussians], layer: HandLayer, s: TrainSettings, out: Path,
                  live_dir: Path, cached: bool) -> list[dict]:
    """train() with a DVCLive logger on rank 0 only."""
    from dvclive import Live

    logger = Live(dir=str(live_dir), save_dvc_exp=False, dvcyaml=None) if world.is_main else nullcontext()
    with logger as live:
        return train(model, e, inputs, views, hand, objects, layer, s, out / "checkpoint.pt", live, cached, world)


def main(argv: list[str] | None = None) -> None:
    params = stage_params("train", __doc__, argv, shared=("hand",))
    p, base = params["train"], Path.cwd()
    out = Path(p["models_dir"]) / p["variant"]
    try:
        asset = hand_from_params(params["hand"])
        e, grasps = examples_from_tables(Path(p["tables_dir"]), Path(p["renders_dir"]), int(p["input_size"]), base,
                                         kinds=("input", "input_aug"))
        views = tables.read_table(Path(p["renders_dir"]) / "views.parquet")
        splats = tables.read_table(Path(p["splats_dir"]) / "splats.parquet")
        hand, objects = load_models(splats, Path(p["hand_ply"]), asset, base)
    except (FileNotFoundError, ValueError) as exc:
        raise SystemExit(f"train failed: {exc}") from None
    split = split_examples(e, grasps, p["zeroshot_family"])
    if not split.train:
        raise SystemExit("train failed: no grasp of a training-split object has an input view")
    dinov2, dvt = backbone_files(p)
    try:
        model, choice = build_model(e, split.train, dinov2, int(p["stride"]), seed=int(p["seed"]), denoiser=dvt,
                                    start=mean_grasp(e, split.train, HandLayer(asset), 1))
    except ValueError as exc:
        raise SystemExit(f"train failed: {exc}") from None
    inputs = cached_inputs(model, e.images, choice.frozen)[split.train]
    s = settings_from(p)
    train_e = e.subset(split.train)
    grasp_views = load_grasp_views(views, train_e.grasp_ids, s.render_size, base) if s.photometric else None
    world = init_world()  # several ranks under torchrun; each trains on its share (its GPU if any), rank 0 writes
    dev = world.device
    try:
        history = _train_ranked(world, model.to(dev), train_e.to(dev), inputs.to(dev),
                                grasp_views.to(dev) if grasp_views else None, hand.to(dev),
                                {k: v.to(dev) for k, v in objects.items()}, HandLayer(asset).to(dev), s, out,
                                Path(p["live_dir"]) / p["variant"], choice.frozen)
    finally:
        close_world(world)
    if not world.is_main:
        return
    save_torch(out / "model.pt", model.state_dict())
    grasps_used = len(set(train_e.grasp_ids))
    info = {"variant": p["variant"], "backbone": dataclasses.asdict(choice), "train_grasps": grasps_used,
            "train_images": len(split.train), "settings": dataclasses.asdict(s), "input_size": int(p["input_size"]),
            "stride": int(p["stride"]), "final": history[-1] if history else {}}
    atomic.write_text(out / "info.json", json.dumps(info, indent=2, sort_keys=True) + "\n")
    log.info("train %s: %d grasps in %d images, backbone %s, final loss %.4g", p["variant"], grasps_used,
             len(split.train), choice.kind, history[-1]["total"] if history else float("nan"))


if __name__ == "__main__":
    main()
