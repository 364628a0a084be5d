"""Training the regressor with the MANO losses and the photometric loss through the 3DGS scene render."""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import torch
from torch import Tensor

from pipeline.core import atomic
from pipeline.hand import HandLayer
from pipeline.hand.frames import to_object
from pipeline.handsplat.scene import render_scene
from pipeline.model.data import Examples, GraspViews, project
from pipeline.model.distributed import World, all_ranks_sum, rank_share, wrap
from pipeline.model.losses import WEIGHTS, ManoTerms, alpha_schedule, image_loss, mano_losses
from pipeline.model.regressor import GraspRegressor, Prediction
from pipeline.splat.gaussians import Gaussians

log = logging.getLogger("grasplat.train")


@dataclass(frozen=True)
class TrainSettings:
    """Optimiser and schedule. The paper's lr is 1e-5 for a pretrained backbone; the small default trains from
    scratch in few steps: lr 1e-3 for the CNN and the MLP, attention_lr 1e-4 for the transformer, its queries,
    input projection and heatmap sharpness (at 1e-3 its attention collapses to the mean grasp). Weight decay
    1e-2 and the step decay (x0.7) are the paper's."""

    epochs: int = 20
    batch_size: int = 16
    lr: float = 1e-3
    attention_lr: float = 1e-4
    weight_decay: float = 1e-2
    lr_step: int = 7
    lr_gamma: float = 0.7
    photometric: bool = True
    photometric_warmup: int = 10  # epochs of the MANO loss alone before the alpha schedule starts (the paper: 0)
    photometric_samples: int = 2  # batch members rendered for L_img per step (rendering dominates the step)
    render_size: int = 48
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


def photometric(pred: Prediction, e: Examples, index: Tensor, views: GraspViews, hand: Gaussians,
                objects: dict[str, Gaussians], layer: HandLayer, s: TrainSettings, gen: torch.Generator) -> Tensor:
    """L_img of the predicted hands with their objects' 3DGS, each from one random predefined view."""
    rot, transl = to_object(pred.wrist_rot, pred.transl, e.wrist_offset[index], e.cam_to_object[index])
    picks = [int(torch.randint(len(views.images[e.grasp_ids[i]]), (1,), generator=gen)) for i in index]
    gids = [e.grasp_ids[i] for i in index]
    viewmats = torch.stack([views.viewmats[g][k:k + 1] for g, k in zip(gids, picks, strict=True)])
    Ks = torch.stack([views.Ks[g][k:k + 1] for g, k in zip(gids, picks, strict=True)])
    targets = torch.stack([views.images[g][k] for g, k in zip(gids, picks, strict=True)])
    out = render_scene(hand, layer, layer.faces, rot, pred.joint_rots, e.betas[index], transl,
                       [objects[e.object_ids[i]] for i in index], None, viewmats, Ks, s.render_size, s.render_size,
                       torch.ones(3, device=targets.device), s.backend)
    return image_loss(out.rgb[:, 0], targets)


def train(model: GraspRegressor, e: Examples, inputs: Tensor, views: GraspViews | None, hand: Gaussians | None,
          objects: dict[str, Gaussians], layer: HandLayer, s: TrainSettings, checkpoint: Path, live=None,
          cached: bool = False, world: World = World()) -> list[dict]:
    """Train model on examples e (inputs: images, or backbone features when cached), resuming from checkpoint
    when it holds an earlier run with the same settings; returns one dict of mean loss terms per epoch.

    With several ranks (torchrun), each takes its share of every epoch, in batches of batch_size, and only
    rank 0 logs and writes the checkpoint."""
    torch.manual_seed(s.seed)
    gen = torch.Generator().manual_seed(s.seed)  # the same on every rank: one order, shared out
    net = wrap(model, world)
    optimizer = torch.optim.AdamW(param_groups(model, s), weight_decay=s.weight_decay)
    scheduler = torch.optim.lr_scheduler.StepLR(optimizer, s.lr_step, s.lr_gamma)
    key = s.fingerprint(e, inputs)
    start, history = _resume(checkpoint, key, model, optimizer, scheduler, gen)
    live = live if world.is_main else None
    for epoch in range(start, s.epochs):
        alpha = alpha_schedule(epoch, s.epochs, s.photometric_warmup) if s.photometric else 1.0
        model.train()
        order = rank_share(torch.randperm(len(e), generator=gen), world)
        sums: dict[str, float] = {"examples": 0.0}
        for first in range(0, len(order), s.batch_size):
            index = order[first:first + s.batch_size]
            pred = net(inputs[index], features=cached)
            terms = mano_losses(predicted_terms(layer, pred, e.betas[index]),
                                mano_targets(layer, e, index, model.transl_mean, model.transl_std), s.weights)
            loss = alpha * terms["mano"] + terms["joints2d"]  # the 2D term (ours) is not scheduled
            if s.photometric and alpha < 1 and views is not None:
                few = slice(0, s.photometric_samples)
                terms["img"] = photometric(_first(pred, few), e, index[few], views, hand, objects, layer, s, gen)
                loss = loss + (1 - alpha) * terms["img"]
            terms["total"] = loss
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            sums["examples"] += len(index)
            for name, value in terms.items():
                sums[name] = sums.get(name, 0.0) + value.item() * len(index)
                if live is not None:
                    live.log_metric(f"train/{name}", value.item())
            if live is not None:
                live.log_metric("train/alpha", alpha)
                live.next_step()
        scheduler.step()
        sums = all_ranks_sum(sums, world)
        count = sums.pop("examples")
        history.append({"epoch": epoch, **{k: v / count for k, v in sums.items()}})
        log.info("epoch %d: %s", epoch, ", ".join(f"{k} {v:.4g}" for k, v in history[-1].items() if k != "epoch"))
        if world.is_main:
            _save(checkpoint, key, model, optimizer, scheduler, gen, epoch, history)
    return history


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


def _save(path: Path, key: str, model, optimizer, scheduler, gen, epoch: int, history: list) -> None:
    state = {"fingerprint": key, "epoch": epoch, "model": model.state_dict(),
             "optimizer": optimizer.state_dict(), "scheduler": scheduler.state_dict(), "rng": gen.get_state(),
             "history": json.dumps(history)}
    save_torch(path, state)


def save_torch(path: Path, obj) -> None:
    """torch.save, atomically (temp file, then rename)."""
    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic.write_bytes(path, buf.getvalue())


def _resume(path: Path, key: str, model, optimizer, scheduler, gen) -> tuple[int, list]:
    if not path.is_file():
        return 0, []
    state = torch.load(path, map_location="cpu", weights_only=True)
    if state.get("fingerprint") != key:
        log.info("checkpoint %s is from other settings or data: starting afresh", path)
        return 0, []
    model.load_state_dict(state["model"])
    optimizer.load_state_dict(state["optimizer"])
    scheduler.load_state_dict(state["scheduler"])
    gen.set_state(state["rng"])
    log.info("resuming from %s after epoch %d", path, state["epoch"])
    return state["epoch"] + 1, json.loads(state["history"])
