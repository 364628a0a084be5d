"""The type of every params.yaml section, in one place: one dataclass per section, one field per key (params.yaml
holds the values and their documentation; pipeline.core.settings coerces and checks them)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from pipeline.core.executor import Compute

Backend = Literal["auto", "gsplat", "cpu", "reference"]  # the 3DGS rasteriser (pipeline.splat.render)
Units = Literal["auto", "m", "cm", "mm"]
SplitName = Literal["train", "val", "test", "zeroshot"]  # an object's split (the objects table)


@dataclass(frozen=True)
class Shards:
    ids: list[int]
    dir: Path

    def __post_init__(self) -> None:
        if self.ids != list(range(len(self.ids))):
            raise ValueError(f"shards.ids must be 0 .. count-1 in order, e.g. [0, 1, 2], not {self.ids}")

    @property
    def count(self) -> int:
        """How many shards the per-object stages split into."""
        return len(self.ids)


@dataclass(frozen=True)
class Hand:
    model: str
    cache_npz: bool


@dataclass(frozen=True)
class Synthesize:
    out_dir: Path
    report_dir: Path
    num_objects: int
    families: list[str]
    seed: int
    texture_size: int
    mesh_root: str
    mesh_units: Units
    attempts: int
    retries: int
    min_grasps: int
    steps: int
    simulated_check: Literal["hold", "contact", "none"]
    workers: int


@dataclass(frozen=True)
class Ingest:
    graspxl_root: str
    graspxl_convention: Literal["original", "tabletop"]
    ycb_root: str
    ycb_units: Units
    lift_threshold_m: float
    test_fraction: float
    val_fraction: float
    max_file_mb: float
    max_frames: int
    max_faces: int
    max_extent_m: float
    max_translation_m: float
    max_angle_rad: float
    out_dir: Path


@dataclass(frozen=True)
class Render:
    tables_dir: Path
    out_dir: Path
    size: int
    fov_deg: float
    supersample: int
    object_views: int
    heldout_every: int
    grasp_views: int
    input_views: int
    hand_poses: int
    hand_views: int
    only: list[str]
    shard: int
    workers: int


@dataclass(frozen=True)
class FitObjects:
    tables_dir: Path
    renders_dir: Path
    out_dir: Path
    gaussians: int
    sh_degree: int
    iterations: int
    backend: Backend
    seed: int
    only: list[str]
    splits: list[SplitName]
    shard: int
    workers: int


@dataclass(frozen=True)
class FitHand:
    renders_dir: Path
    tables_dir: Path
    splats_dir: Path
    out_dir: Path
    per_face: int
    sh_degree: int
    iterations: int
    backend: Backend
    seed: int


@dataclass(frozen=True)
class Collision:
    tables_dir: Path
    out_dir: Path
    convex_ratio: float
    threshold: float
    max_parts: int
    seed: int
    workers: int


@dataclass(frozen=True)
class Variant:
    backbone: Literal["pretrained", "small"]
    photometric: bool
    alpha_schedule: bool
    input_size: int
    stride: int
    pose_transl: bool
    train_objects: int

    def __post_init__(self) -> None:
        if self.train_objects < 0:
            raise ValueError(f"train_objects must be 0 (every training object) or a count, not {self.train_objects}")


@dataclass(frozen=True)
class Train:
    variant: str
    tables_dir: Path
    renders_dir: Path
    splats_dir: Path
    hand_ply: Path
    models_dir: Path
    live_dir: Path
    dinov2_checkpoint: str
    dvt_checkpoint: str
    zeroshot_family: str
    seeds: list[int]
    head_width: int
    head_layers: int
    photometric_warmup: int
    epochs: int
    batch_size: int
    lr: float
    attention_lr: float
    weight_decay: float
    lr_step: int
    lr_gamma: float
    render_size: int
    photometric_crop: bool
    crop_margin: float
    photometric_samples: int
    val_img: Literal["all", "photometric", "none"]
    joints2d_weight: float
    joints2d_scheduled: bool
    backend: Backend


@dataclass(frozen=True)
class Evaluate:
    variant: str
    predictions_dir: Path
    metrics_dir: Path


@dataclass(frozen=True)
class Simulate:
    tables_dir: Path
    renders_dir: Path
    predictions_dir: Path
    collision_dir: Path
    out_dir: Path
    metrics_file: Path
    baselines_from: str
    variants: list[str]
    hands: list[Literal["mano_capsule", "softhand"]]
    save_mjcf: list[str]
    timestep: float
    solver: Literal["newton", "cg", "pgs"]
    cone: Literal["elliptic", "pyramidal"]
    friction: float
    torsional_friction: float
    condim: int
    impratio: float
    contact_timeconst: float
    density: float
    finger_kp: float
    open_angle: float
    squeeze: float
    hold_time: float
    hold_force_g: float
    max_penetration_m: float
    min_fingers: int
    max_displacement_m: float
    max_rotation_deg: float
    workers: int


@dataclass(frozen=True)
class Compare:
    predictions_dir: Path
    trials_file: Path
    reference: str
    resamples: int
    out_file: Path


@dataclass(frozen=True)
class Report:
    out_file: Path
    snapshots: int
    gallery_objects: int
    backend: Backend


SECTIONS: dict[str, type] = {
    "compute": Compute, "shards": Shards, "hand": Hand, "synthesize": Synthesize, "ingest": Ingest,
    "render": Render, "fit_objects": FitObjects, "fit_hand": FitHand, "collision": Collision, "variants": Variant,
    "train": Train, "evaluate": Evaluate, "simulate": Simulate, "compare": Compare, "report": Report,
}
MAPPINGS = {"variants"}  # sections that map names to one of their type each
