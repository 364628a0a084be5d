"""The train stage's work: one named variant of the grasp regressor trained on the training split (the MANO
losses, then the photometric loss through the 3DGS scene), on every torchrun rank, logged with DVCLive."""

from __future__ import annotations

import dataclasses
from contextlib import nullcontext
from pathlib import Path

from torch import Tensor

from pipeline.core import tables
from pipeline.core.config import Train, Variant
from pipeline.core.settings import pick
from pipeline.hand import HandAsset, HandLayer
from pipeline.model.data import Examples, GraspViews, load_grasp_views
from pipeline.model.distributed import World, close_world, init_world
from pipeline.model.experiment import (
    build_model,
    cached_inputs,
    examples_from_tables,
    load_models,
    mean_grasp,
    split_examples,
)
from pipeline.model.losses import WEIGHTS
from pipeline.model.regressor import GraspRegressor
from pipeline.model.train import TrainSettings, train
from pipeline.splat.gaussians import Gaussians


@dataclasses.dataclass(frozen=True)
class Trained:
    """What rank 0 keeps of a training run: the weights and the run's summary for info.json."""

    state: dict
    info: dict


def train_settings(section: Train, variant: Variant) -> TrainSettings:
    """The optimiser settings of the train section for variant (its photometric switch; no L_pose and L_transl
    without pose_transl)."""
    weights = dict(WEIGHTS, **({} if variant.pose_transl else {"pose": 0.0, "transl": 0.0}))
    return pick(TrainSettings, section, photometric=variant.photometric, weights=weights)


def _train_ranked(world: World, model: GraspRegressor, e: Examples, inputs: Tensor, views: GraspViews | None,
                  hand: Gaussians, objects: dict[str, Gaussians], layer: HandLayer, s: TrainSettings, out: Path,
                  live_dir: Path, cached: bool) -> list[dict]:
    """train() with a DVCLive logger on rank 0 only."""
    from dvclive import Live

    logger = Live(dir=str(live_dir), save_dvc_exp=False, dvcyaml=None) if world.is_main else nullcontext()
    with logger as live:
        return train(model, e, inputs, views, hand, objects, layer, s, out / "checkpoint.pt", live, cached, world)


def train_variant(asset: HandAsset, section: Train, name: str, variant: Variant, base: Path) -> Trained | None:
    """Train variant name of the train section (checkpoints in models_dir/name, logs in live_dir/name); returns
    the result on rank 0 and None on the other ranks. Raises FileNotFoundError or ValueError on missing inputs."""
    e, grasps = examples_from_tables(section.tables_dir, section.renders_dir, variant.input_size, base,
                                     kinds=("input", "input_aug"))
    views = tables.read_table(section.renders_dir / "views.parquet")
    splats = tables.read_table(section.splats_dir / "splats.parquet")
    hand, objects = load_models(splats, section.hand_ply, asset, base)
    split = split_examples(e, grasps, section.zeroshot_family)
    if not split.train:
        raise ValueError("no grasp of a training-split object has an input view")
    model, choice = build_model(e, split.train, section.dinov2_checkpoint or None, variant.stride, seed=section.seed,
                                denoiser=section.dvt_checkpoint or None,
                                start=mean_grasp(e, split.train, HandLayer(asset), 1))
    inputs = cached_inputs(model, e.images, choice.frozen)[split.train]
    s = train_settings(section, variant)
    train_e = e.subset(split.train)
    grasp_views = load_grasp_views(views, train_e.grasp_ids, s.render_size, base) if s.photometric else None
    world = init_world()  # several ranks under torchrun; each trains on its share (its GPU if any), rank 0 writes
    dev = world.device
    try:
        history = _train_ranked(world, model.to(dev), train_e.to(dev), inputs.to(dev),
                                grasp_views.to(dev) if grasp_views else None, hand.to(dev),
                                {k: v.to(dev) for k, v in objects.items()}, HandLayer(asset).to(dev), s,
                                section.models_dir / name, section.live_dir / name, choice.frozen)
    finally:
        close_world(world)
    if not world.is_main:
        return None
    info = {"variant": name, "backbone": dataclasses.asdict(choice), "train_grasps": len(set(train_e.grasp_ids)),
            "train_images": len(split.train), "settings": dataclasses.asdict(s), "input_size": variant.input_size,
            "stride": variant.stride, "final": history[-1] if history else {}}
    return Trained(model.state_dict(), info)
