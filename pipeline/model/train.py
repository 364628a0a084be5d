"""Training the regressor with the MANO losses and the photometric loss through the 3DGS scene render, keeping
the epoch that does best on the validation split."""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import io
import json
import logging
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import torch
from torch import Tensor

from pipeline.core import atomic
from pipeline.core.ids import stable_hash
from pipeline.hand import HandLayer
from pipeline.model.data import Examples, GraspViews, project
from pipeline.model.distributed import World, all_ranks_sum, rank_share, wrap
from pipeline.model.losses import WEIGHTS, ManoTerms, alpha_schedule, mano_losses
from pipeline.model.metrics import mean_joint_error_cm, rotation_error_deg, translation_error_cm
from pipeline.model.photometric import photometric
from pipeline.model.regressor import GraspRegressor, Prediction
from pipeline.splat.gaussians import Gaussians

log = logging.getLogger("grasplat.train")


@dataclass(frozen=True)
class TrainSettings:
    """Optimiser and schedule. The paper's lr is 1e-5 for a pretrained backbone; the default trains the head
    in few steps: lr 1e-3 for the MLP (and a trainable CNN), attention_lr 1e-4 for the transformer, its queries,
    input projection and heatmap sharpness (at 1e-3 its attention collapses to the mean grasp). Weight decay
    1e-2 and the step decay (x0.7) are the paper's. alpha_schedule without photometric is the schedule-only
    control: L_mano weighted by the alpha schedule, no L_img."""

    epochs: int = 9
    batch_size: int = 16
    lr: float = 1e-3
    attention_lr: float = 1e-4
    weight_decay: float = 1e-2
    lr_step: int = 7
    lr_gamma: float = 0.7
    photometric: bool = True
    alpha_schedule: bool = True  # weight L_mano by the alpha schedule (with L_img: the paper's loss)
    photometric_warmup: int = 0  # epochs of the MANO loss alone before the alpha schedule starts (the paper's 0)
    photometric_samples: int = 2  # batch members rendered for L_img per step (rendering dominates the step)
    render_size: int = 96
    photometric_crop: bool = True  # the grasp views' square around hand and object (else the whole view)
    crop_margin: float = 0.05  # of that square's side, on every edge
    joints2d_scheduled: bool = False  # weight the 2D joint term by alpha too (else it stays on throughout)
    weights: dict = field(default_factory=lambda: dict(WEIGHTS))
    seed: int = 0
    backend: str = "auto"

    def fingerprint(self, e: Examples, inputs: Tensor) -> str:
        """Identifies these settings on these examples: a checkpoint of other settings or data is not resumed."""
        h = hashlib.sha256(json.dumps(dataclasses.asdict(self), sort_keys=True).encode())
        h.update("\n".join(e.grasp_ids).encode())
        for t in (inputs, e.wrist_rot, e.hand_pose, e.betas, e.transl, e.cam_to_object):
            h.update(t.detach().contiguous().numpy().tobytes())
        return h.hexdigest()[:16]


@dataclass
class Scene:
    """What the photometric loss renders: the fitted hand and object models and the grasp views."""

    hand: Gaussians
    objects: dict[str, Gaussians]
    views: GraspViews


@dataclass
class Validation:
    """The validation split's canonical input views: examples, their inputs (images or cached features) and, for
    L_img, their grasp views."""

    e: Examples
    inputs: Tensor
    views: GraspViews | None


def mano_targets(layer: HandLayer, e: Examples, index: Tensor, transl_mean: Tensor, transl_std: Tensor) -> ManoTerms:
    """Ground-truth vertices and joints (mm), rotations and normalised translation of examples index."""
    with torch.no_grad():
        out = layer(e.wrist_rot[index], e.hand_pose[index], e.betas[index], e.transl[index])
        joints = layer.full_pose(e.hand_pose[index])
    return ManoTerms(verts=out.vertices * 1000, joints=out.joints21 * 1000,
                     rotations=torch.cat([e.wrist_rot[index, None], joints], 1),
                     transl=(e.transl[index] - transl_mean) / transl_std,
                     joints2d=project(out.joints21, e.intrinsics[index]).clamp(0, 1))


def predicted_terms(layer: HandLayer, pred: Prediction, betas: Tensor) -> ManoTerms:
    out = layer(pred.wrist_rot, pred.joint_rots, betas, pred.transl)
    return ManoTerms(verts=out.vertices * 1000, joints=out.joints21 * 1000,
                     rotations=torch.cat([pred.wrist_rot[:, None], pred.joint_rots], 1), transl=pred.transl_norm,
                     joints2d=pred.joints2d)


def train(model: GraspRegressor, e: Examples, inputs: Tensor, scene: Scene | None, layer: HandLayer,
          s: TrainSettings, checkpoint: Path, live=None, cached: bool = False, world: World = World(),
          val: Validation | None = None) -> tuple[list[dict], int]:
    """Train model on examples e (inputs: images, or backbone features when cached), resuming from checkpoint
    when it holds an earlier run with the same settings; returns one dict of mean loss terms (and validation
    errors) per epoch and the epoch kept: the one with the lowest validation MJE (the last without val), whose
    weights model holds on return. It runs with torch's deterministic algorithms: with two or more CPU threads
    the photometric variants' bytes otherwise differ from run to run.

    With several ranks (torchrun), each takes its share of every epoch, in batches of batch_size, and only
    rank 0 logs and writes the checkpoint."""
    with deterministic_algorithms():
        return _train(model, e, inputs, scene, layer, s, checkpoint, live, cached, world, val)


@contextmanager
def deterministic_algorithms() -> Iterator[None]:
    """Torch's deterministic algorithms for the block (warning where an op has none), the caller's mode after."""
    enabled = torch.are_deterministic_algorithms_enabled()
    warn_only = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.use_deterministic_algorithms(True, warn_only=True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(enabled, warn_only=warn_only)


def _train(model: GraspRegressor, e: Examples, inputs: Tensor, scene: Scene | None, layer: HandLayer,
           s: TrainSettings, checkpoint: Path, live, cached: bool, world: World,
           val: Validation | None) -> tuple[list[dict], int]:
    torch.manual_seed(s.seed)
    loop = _Loop(model, wrap(model, world), e, inputs, scene, layer, s, cached, _generators(s.seed),
                 live if world.is_main else None)
    key = s.fingerprint(e, inputs)
    run = _resume(checkpoint, key, loop)
    for epoch in range(run.next_epoch, s.epochs):
        alpha = alpha_schedule(epoch, s.epochs, s.photometric_warmup) if s.alpha_schedule else 1.0
        model.train()
        order = rank_share(torch.randperm(len(e), generator=loop.gens["order"]), world)
        sums = all_ranks_sum(loop.epoch(order, alpha), world)
        loop.scheduler.step()
        count = sums.pop("examples")
        entry = {"epoch": epoch, **{k: v / count for k, v in sums.items()}, **loop.shares(order, alpha, epoch)}
        entry.update(validate(model, val, scene, layer, s, cached) if val is not None else {})
        run.record(entry, model, has_val=val is not None)
        loop.log_epoch(entry)
        log.info("epoch %d: %s", epoch, ", ".join(f"{k} {v:.4g}" for k, v in entry.items() if k != "epoch"))
        if world.is_main:
            _save(checkpoint, key, loop, run)
    if run.best_state is not None:
        model.load_learned_state(run.best_state)
    return run.history, run.best_epoch


def _generators(seed: int) -> dict[str, torch.Generator]:
    """Separate streams for the batch order and the photometric view picks, so every variant of one seed sees the
    same batches whether or not it renders."""
    return {"order": torch.Generator().manual_seed(seed),
            "views": torch.Generator().manual_seed(stable_hash(f"views-{seed}") % 2**63)}


class _Loop:
    """One training run's model, optimiser, data and streams: the epochs' batches and the gradient shares."""

    def __init__(self, model: GraspRegressor, net, e: Examples, inputs: Tensor, scene: Scene | None,
                 layer: HandLayer, s: TrainSettings, cached: bool, gens: dict, live) -> None:
        self.model, self.net, self.e, self.inputs, self.scene, self.layer = model, net, e, inputs, scene, layer
        self.s, self.cached, self.gens, self.live = s, cached, gens, live
        self.optimizer = torch.optim.AdamW(param_groups(model, s), weight_decay=s.weight_decay)
        self.scheduler = torch.optim.lr_scheduler.StepLR(self.optimizer, s.lr_step, s.lr_gamma)

    def terms(self, net, index: Tensor, alpha: float, gen: torch.Generator) -> dict[str, Tensor]:
        """The loss terms of one batch: L_mano's, the 2D joint term, L_img when on, and each weighted part."""
        s, e, layer, scene = self.s, self.e, self.layer, self.scene
        pred = net(self.inputs[index], features=self.cached)
        terms = mano_losses(predicted_terms(layer, pred, e.betas[index]),
                            mano_targets(layer, e, index, self.model.transl_mean, self.model.transl_std), s.weights)
        parts = {"mano": alpha * terms["mano"],
                 "joints2d": (alpha if s.joints2d_scheduled else 1.0) * terms["joints2d"]}
        if s.photometric and alpha < 1 and scene is not None:
            few = slice(0, s.photometric_samples)
            terms["img"] = photometric(_first(pred, few), e, index[few], scene.views, scene.hand, scene.objects,
                                       layer, s.render_size, s.backend, gen)
            parts["img"] = (1 - alpha) * terms["img"]
        terms["total"] = sum(parts.values())
        return terms | {f"part/{k}": v for k, v in parts.items()}

    def epoch(self, order: Tensor, alpha: float) -> dict[str, float]:
        """One pass over order in batches; returns each term summed over the examples (and their count)."""
        sums: dict[str, float] = {"examples": 0.0}
        for first in range(0, len(order), self.s.batch_size):
            index = order[first:first + self.s.batch_size]
            terms = self.terms(self.net, index, alpha, self.gens["views"])
            self.optimizer.zero_grad(set_to_none=True)
            terms["total"].backward()
            self.optimizer.step()
            sums["examples"] += len(index)
            for name, value in terms.items():
                if not name.startswith("part/"):
                    sums[name] = sums.get(name, 0.0) + value.item() * len(index)
                    if self.live is not None:
                        self.live.log_metric(f"train/{name}", value.item())
            if self.live is not None:
                self.live.log_metric("train/alpha", alpha)
                self.live.next_step()
        return sums

    def shares(self, order: Tensor, alpha: float, epoch: int) -> dict[str, float]:
        """Each weighted term's share of the summed gradient norms on this rank's first batch of the epoch (its own
        forward pass and view picks, so training's streams are untouched)."""
        gen = torch.Generator().manual_seed(stable_hash(f"shares-{self.s.seed}-{epoch}") % 2**63)
        buffers = {name: b.clone() for name, b in self.model.named_buffers()}  # batch norms: left as they were
        terms = self.terms(self.model, order[:self.s.batch_size], alpha, gen)
        params = [p for p in self.model.parameters() if p.requires_grad]
        norms = {}
        for name in ("mano", "joints2d", "img"):
            part = terms.get(f"part/{name}")
            grads = torch.autograd.grad(part, params, retain_graph=True, allow_unused=True) if part is not None else []
            norms[name] = float(sum(float((g.double() ** 2).sum()) for g in grads if g is not None)) ** 0.5
        with torch.no_grad():
            for name, b in self.model.named_buffers():
                b.copy_(buffers[name])
        total = sum(norms.values()) or 1.0
        self.optimizer.zero_grad(set_to_none=True)
        return {f"grad_share/{k}": v / total for k, v in norms.items()}

    def log_epoch(self, entry: dict) -> None:
        """The epoch's validation errors and gradient shares, at the step of its last batch."""
        if self.live is None:
            return
        for name, value in entry.items():
            if name.startswith(("val/", "grad_share/")):
                self.live.log_metric(name, value)


@torch.no_grad()
def validate(model: GraspRegressor, val: Validation, scene: Scene | None, layer: HandLayer, s: TrainSettings,
             cached: bool) -> dict[str, float]:
    """Mean joint, wrist-rotation and translation errors on the validation split, and L_img of its predictions
    from each grasp's first view when the scene is given."""
    model.eval()
    e = val.e
    pred = model(val.inputs, features=cached)
    gt = layer(e.wrist_rot, e.hand_pose, e.betas, e.transl).joints21
    out = {"val/mje_cm": float(mean_joint_error_cm(layer(pred.wrist_rot, pred.joint_rots, e.betas, pred.transl)
                                                   .joints21, gt).mean()),
           "val/rre_deg": float(rotation_error_deg(pred.wrist_rot, e.wrist_rot).mean()),
           "val/transl_cm": float(translation_error_cm(pred.transl, e.transl).mean())}
    if scene is not None and val.views is not None:  # every grasp's first view: the same views every epoch
        out["val/img"] = float(photometric(pred, e, torch.arange(len(e)), val.views, scene.hand, scene.objects,
                                           layer, s.render_size, s.backend, None))
    model.train()
    return out


def param_groups(model: GraspRegressor, s: TrainSettings) -> list[dict]:
    """Trainable parameters: the head's attention part at attention_lr, the rest (CNN, MLP) at lr."""
    attention, rest = [], []
    for name, p in model.named_parameters():
        if p.requires_grad:
            is_attention = name.startswith("head.") and not name.startswith("head.mlp.")
            (attention if is_attention else rest).append(p)
    return [{"params": rest, "lr": s.lr}, {"params": attention, "lr": s.attention_lr}]


def _first(pred: Prediction, few: slice) -> Prediction:
    return Prediction(pred.wrist_rot[few], pred.joint_rots[few], pred.transl[few], pred.transl_norm[few],
                      pred.joints2d[few])


def save_torch(path: Path, obj) -> None:
    """torch.save, atomically (temp file, then rename)."""
    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic.write_bytes(path, buf.getvalue())


@dataclass
class _Run:
    """Where a run stands: its epochs so far and the best one by validation MJE (the last without validation)."""

    history: list = field(default_factory=list)
    best_epoch: int = -1
    best_mje: float = float("inf")
    best_state: dict | None = None

    @property
    def next_epoch(self) -> int:
        return len(self.history)

    def record(self, entry: dict, model: GraspRegressor, has_val: bool) -> None:
        """Add an epoch; it becomes the best when its validation MJE is the lowest yet (always without val)."""
        self.history.append(entry)
        mje = entry["val/mje_cm"] if has_val else None
        if self.best_state is None or mje is None or mje < self.best_mje:
            self.best_epoch, self.best_mje = entry["epoch"], float("inf") if mje is None else mje
            self.best_state = copy.deepcopy(model.learned_state())


def _save(path: Path, key: str, loop: _Loop, run: _Run) -> None:
    state = {"fingerprint": key, "model": loop.model.learned_state(), "optimizer": loop.optimizer.state_dict(),
             "scheduler": loop.scheduler.state_dict(), "rng": {k: g.get_state() for k, g in loop.gens.items()},
             "history": json.dumps(run.history), "best_epoch": run.best_epoch, "best_mje": run.best_mje,
             "best_state": run.best_state}
    save_torch(path, state)


def _resume(path: Path, key: str, loop: _Loop) -> _Run:
    """The run saved at path when it has these settings and data (its weights, optimiser and streams restored
    into loop), else a fresh one."""
    if not path.is_file():
        return _Run()
    state = torch.load(path, map_location="cpu", weights_only=True)
    if state.get("fingerprint") != key:
        log.info("checkpoint %s is from other settings or data: starting afresh", path)
        return _Run()
    loop.model.load_learned_state(state["model"])
    loop.optimizer.load_state_dict(state["optimizer"])
    loop.scheduler.load_state_dict(state["scheduler"])
    for name, gen in loop.gens.items():
        gen.set_state(state["rng"][name])
    run = _Run(json.loads(state["history"]), state["best_epoch"], state["best_mje"], state["best_state"])
    log.info("resuming from %s after epoch %d", path, run.next_epoch - 1)
    return run
