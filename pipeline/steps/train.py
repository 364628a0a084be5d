"""The train stage's work: one named variant of the grasp regressor trained on the training split once per seed
(the MANO losses, then the photometric loss through the 3DGS scene), the epoch kept by the validation split, on
every torchrun rank, logged with DVCLive."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
from torch import Tensor

from pipeline.core import tables
from pipeline.core.config import Train, Variant
from pipeline.core.settings import pick
from pipeline.hand import HandAsset, HandLayer
from pipeline.model.data import Examples, GraspViews, load_grasp_views
from pipeline.model.distributed import World, close_world, init_world
from pipeline.model.experiment import (
    Split,
    build_model,
    cached_inputs,
    examples_from_tables,
    load_models,
    mean_grasp,
    split_examples,
)
from pipeline.model.feature_cache import cache_dir
from pipeline.model.head import HeadConfig
from pipeline.model.losses import WEIGHTS
from pipeline.model.train import Scene, TrainSettings, Validation, train


@dataclass(frozen=True)
class Trained:
    """What rank 0 keeps of one seed's run: the learned weights and the run's summary for info.json."""

    state: dict
    info: dict


@dataclass
class Prepared:
    """A variant's data, loaded once for all its seeds."""

    e: Examples  # every input view (canonical and jittered)
    grasps: pa.Table
    split: Split
    scene: Scene  # the photometric loss's models and the training grasps' views
    val_views: GraspViews | None
    feature_cache: Path | None  # frozen-backbone features shared with other variants (feature_cache.py)


def train_settings(section: Train, variant: Variant, seed: int) -> TrainSettings:
    """The optimiser settings of the train section for variant and seed (its photometric and schedule switches;
    no L_pose and L_transl without pose_transl; the 2D term's weight)."""
    weights = dict(WEIGHTS, joints2d=section.joints2d_weight,
                   **({} if variant.pose_transl else {"pose": 0.0, "transl": 0.0}))
    return pick(TrainSettings, section, photometric=variant.photometric, alpha_schedule=variant.alpha_schedule,
                weights=weights, seed=seed)


def head_config(section: Train) -> HeadConfig:
    """The head's widths from the train section."""
    return HeadConfig(d_model=section.head_width, encoder_layers=section.head_layers,
                      decoder_layers=section.head_layers, mlp_hidden=2 * section.head_width)


def prepare(asset: HandAsset, section: Train, variant: Variant, base: Path) -> Prepared:
    """Examples, split and, for the photometric loss or its validation L_img (for the variants section.val_img
    names), the fitted models and grasp views; raises FileNotFoundError or ValueError on missing inputs."""
    e, grasps = examples_from_tables(section.tables_dir, section.renders_dir, variant.input_size, base,
                                     kinds=("input", "input_aug"))
    split = split_examples(e, grasps, section.zeroshot_family, variant.train_objects)
    if not split.train:
        raise ValueError("no grasp of a training-split object has an input view")
    splats = tables.read_table(section.splats_dir / "splats.parquet")
    hand, objects = load_models(splats, section.hand_ply, asset, base)
    views = tables.read_table(section.renders_dir / "views.parquet")
    margin = section.crop_margin if section.photometric_crop else None
    train_ids = sorted({e.grasp_ids[i] for i in split.train})
    val_ids = sorted({e.grasp_ids[i] for i in split.val})
    scene = Scene(hand, objects, load_grasp_views(views, train_ids, section.render_size, base, margin))
    val_img = section.val_img == "all" or (section.val_img == "photometric" and variant.photometric)
    val_views = load_grasp_views(views, val_ids, section.render_size, base, margin) if val_ids and val_img else None
    return Prepared(e, grasps, split, scene, val_views, cache_dir(base))


def _canonical(e: Examples, index: list[int]) -> list[int]:
    """The examples of index that are a grasp's canonical input view (its first, by view order)."""
    seen, out = set(), []
    for i in index:
        if e.grasp_ids[i] not in seen:
            seen.add(e.grasp_ids[i])
            out.append(i)
    return out


class SeedLog:
    """A DVCLive logger seen by one seed's run: its metrics under seed-<k>/, its steps from 0."""

    def __init__(self, live, seed: int) -> None:
        self.live, self.prefix = live, f"seed-{seed}"
        live.step = 0

    def log_metric(self, name: str, value: float, plot: bool = True) -> None:
        self.live.log_metric(f"{self.prefix}/{name}", value, plot=plot)

    def next_step(self) -> None:
        self.live.next_step()


def _train_seed(asset: HandAsset, p: Prepared, section: Train, name: str, variant: Variant, seed: int,
                features: Tensor | None, world: World, live) -> tuple[Trained | None, Tensor | None]:
    """One seed's run (checkpoint in models_dir/name/seed-<seed>); returns its result on rank 0 (None on the
    others) and the frozen backbone's features of every input view, for the next seed (features: those)."""
    e, split = p.e, p.split
    model, choice = build_model(e, split.train, variant.backbone, section.dinov2_checkpoint or None, variant.stride,
                                head_config(section), seed, section.dvt_checkpoint or None,
                                start=mean_grasp(e, split.train, HandLayer(asset), 1))
    if choice.frozen and features is None:
        features = cached_inputs(model, e.images, True, cache=p.feature_cache)
    inputs, s, dev = features if choice.frozen else e.images, train_settings(section, variant, seed), world.device
    val_index = _canonical(e, split.val)
    val = Validation(e.subset(val_index).to(dev), inputs[val_index].to(dev),
                     p.val_views.to(dev) if p.val_views else None) if val_index else None
    scene = Scene(p.scene.hand.to(dev), {k: v.to(dev) for k, v in p.scene.objects.items()}, p.scene.views.to(dev))
    history, best = train(model.to(dev), e.subset(split.train).to(dev), inputs[split.train].to(dev), scene,
                          HandLayer(asset).to(dev), s, section.models_dir / name / f"seed-{seed}" / "checkpoint.pt",
                          SeedLog(live, seed) if live is not None else None, choice.frozen, world, val)
    if not world.is_main:
        return None, features
    kept = next((h for h in history if h["epoch"] == best), {})
    info = {"variant": name, "seed": seed, "backbone": dataclasses.asdict(choice),
            "train_objects": variant.train_objects,
            "train_grasps": len({e.grasp_ids[i] for i in split.train}), "train_images": len(split.train),
            "val_grasps": len(val_index), "settings": dataclasses.asdict(s), "input_size": variant.input_size,
            "stride": variant.stride, "head": dataclasses.asdict(head_config(section)), "kept_epoch": best,
            "kept_by": "validation MJE" if val is not None else "last epoch (no validation split)",
            "kept": kept, "final": history[-1] if history else {}}
    return Trained(model.cpu().learned_state(), info), features


def train_variant(asset: HandAsset, section: Train, name: str, variant: Variant, base: Path,
                  done: Callable[[int, Trained], None]) -> None:
    """Train variant name once per seed of section.seeds, on every torchrun rank (each its share, its GPU if
    any), logging to live_dir/name on rank 0, where done(seed, result) is called after each seed. Raises
    FileNotFoundError or ValueError on missing inputs."""
    from dvclive import Live

    prepared, features = prepare(asset, section, variant, base), None
    world = init_world()
    try:
        logger = (Live(dir=str(section.live_dir / name), save_dvc_exp=False, dvcyaml=None) if world.is_main
                  else nullcontext())
        with logger as live:
            for seed in section.seeds:
                trained, features = _train_seed(asset, prepared, section, name, variant, seed, features, world, live)
                if trained is not None:
                    done(seed, trained)
    finally:
        close_world(world)
