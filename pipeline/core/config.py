"""The type of every params.yaml section, in one place: one dataclass per section, one field per key (params.yaml
holds the values and their documentation; pipeline.core.settings coerces and checks them)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

from pipeline.core.executor import Compute
from pipeline.core.settings import NonEmpty, Range

Backend = Literal["auto", "gsplat", "cpu", "reference"]  # the 3DGS rasteriser (pipeline.splat.render)
Units = Literal["auto", "m", "cm", "mm"]
SplitName = Literal["train", "val", "test", "zeroshot"]  # an object's split (the objects table)
Count = Annotated[int, Range(low=1)]
Index = Annotated[int, Range(low=0)]
Positive = Annotated[float, Range(above=0)]
NonNegative = Annotated[float, Range(low=0)]
Fraction = Annotated[float, Range(low=0, below=1)]
Pixels = Annotated[int, Range(8, 4096)]
ShDegree = Annotated[int, Range(0, 3)]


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
class Inputs:
    out_file: Path


@dataclass(frozen=True)
class Hand:
    model: str
    cache_npz: bool


@dataclass(frozen=True)
class Synthesize:
    out_dir: Path
    report_dir: Path
    num_objects: Index
    families: Annotated[list[str], NonEmpty()]
    seed: int
    texture_size: Annotated[int, Range(4, 8192)]
    mesh_root: str
    mesh_units: Units
    attempts: Count
    retries: Index
    min_grasps: Count
    steps: Count
    simulated_check: Literal["hold", "contact", "none"]
    workers: Count


@dataclass(frozen=True)
class Ingest:
    graspxl_root: str
    graspxl_convention: Literal["original", "tabletop", "auto"]
    ycb_root: str
    ycb_units: Units
    lift_threshold_m: Positive
    test_fraction: Fraction
    val_fraction: Fraction
    max_file_mb: Positive
    max_frames: Annotated[int, Range(low=2)]
    max_faces: Count
    max_extent_m: Positive
    max_translation_m: Positive
    max_angle_rad: Positive
    out_dir: Path


@dataclass(frozen=True)
class Render:
    tables_dir: Path
    out_dir: Path
    size: Pixels
    fov_deg: Annotated[float, Range(above=0, below=180)]
    supersample: Annotated[int, Range(1, 8)]
    object_views: Count
    heldout_every: Count
    grasp_views: Count
    input_views: Count
    hand_poses: Index
    hand_views: Index
    only: list[str]
    shard: Index
    workers: Count


@dataclass(frozen=True)
class FitObjects:
    tables_dir: Path
    renders_dir: Path
    out_dir: Path
    gaussians: Count
    sh_degree: ShDegree
    iterations: Count
    backend: Backend
    seed: int
    only: list[str]
    splits: Annotated[list[SplitName], NonEmpty()]
    shard: Index
    workers: Count


@dataclass(frozen=True)
class FitHand:
    renders_dir: Path
    tables_dir: Path
    splats_dir: Path
    out_dir: Path
    per_face: Count
    sh_degree: ShDegree
    iterations: Count
    backend: Backend
    seed: int


@dataclass(frozen=True)
class Collision:
    tables_dir: Path
    out_dir: Path
    convex_ratio: Positive
    threshold: Positive
    max_parts: Count
    seed: int
    workers: Count


@dataclass(frozen=True)
class Variant:
    backbone: Literal["pretrained", "small"]
    photometric: bool
    alpha_schedule: bool
    input_size: Pixels
    stride: Count
    pose_transl: bool
    train_objects: Index  # 0: every training object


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
    seeds: Annotated[list[int], NonEmpty()]
    head_width: Count
    head_layers: Count
    photometric_warmup: Index
    epochs: Count
    batch_size: Count
    lr: Positive
    attention_lr: Positive
    weight_decay: NonNegative
    lr_step: Count
    lr_gamma: Annotated[float, Range(above=0, high=1)]
    render_size: Pixels
    photometric_crop: bool
    crop_margin: NonNegative
    photometric_samples: Count
    val_img: Literal["all", "photometric", "none"]
    joints2d_weight: NonNegative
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
    hands: Annotated[list[str], NonEmpty()]  # names of pipeline.sim.hands.HANDS (the simulate stage checks them)
    menagerie_root: str
    save_mjcf: list[str]
    timestep: Positive
    solver: Literal["newton", "cg", "pgs"]
    cone: Literal["elliptic", "pyramidal"]
    friction: NonNegative
    torsional_friction: NonNegative
    condim: Count
    impratio: Positive
    contact_timeconst: Positive
    density: Positive
    finger_kp: Positive
    open_angle: float
    squeeze: NonNegative
    hold_time: Positive
    hold_force_g: NonNegative
    max_penetration_m: NonNegative
    min_fingers: Annotated[int, Range(0, 5)]
    max_displacement_m: Positive
    max_rotation_deg: Positive
    workers: Count


@dataclass(frozen=True)
class Compare:
    predictions_dir: Path
    trials_file: Path
    reference: str
    resamples: Count
    out_file: Path
    rows_dir: Path


@dataclass(frozen=True)
class Report:
    out_file: Path
    snapshots: Index
    gallery_objects: Index
    backend: Backend
    study_table1: str


SECTIONS: dict[str, type] = {
    "compute": Compute, "shards": Shards, "inputs": Inputs, "hand": Hand, "synthesize": Synthesize, "ingest": Ingest,
    "render": Render, "fit_objects": FitObjects, "fit_hand": FitHand, "collision": Collision, "variants": Variant,
    "train": Train, "evaluate": Evaluate, "simulate": Simulate, "compare": Compare, "report": Report,
}
MAPPINGS = {"variants"}  # sections that map names to one of their type each
