"""Train one named variant of the grasp regressor (MANO losses, then the photometric loss through 3DGS)."""

from __future__ import annotations

import dataclasses
import json
import logging
import os
from pathlib import Path

from pipeline import atomic, tables
from pipeline.hand import HandLayer
from pipeline.model.data import load_grasp_views
from pipeline.model.experiment import build_model, cached_inputs, examples_from_tables, load_models, split_examples
from pipeline.model.losses import WEIGHTS
from pipeline.model.train import TrainSettings, save_torch, train
from stages._cli import hand_from_params, stage_params

log = logging.getLogger("grasplat.train")


def settings_from(p: dict) -> TrainSettings:
    weights = dict(WEIGHTS, **({} if p["pose_transl"] else {"pose": 0.0, "transl": 0.0}))
    return TrainSettings(epochs=int(p["epochs"]), batch_size=int(p["batch_size"]), lr=float(p["lr"]),
                         weight_decay=float(p["weight_decay"]), lr_step=int(p["lr_step"]),
                         lr_gamma=float(p["lr_gamma"]), photometric=bool(p["photometric"]),
                         render_size=int(p["render_size"]), photometric_samples=int(p["photometric_samples"]),
                         weights=weights, seed=int(p["seed"]),
                         backend=p["backend"])


def main(argv: list[str] | None = None) -> None:
    from dvclive import Live

    params = stage_params("train", __doc__, argv, shared=("hand",))
    p, base = params["train"], Path.cwd()
    out = Path(p["models_dir"]) / p["variant"]
    checkpoint = p["dinov2_checkpoint"] or os.environ.get("GRASPLAT_DINOV2", "")
    try:
        asset = hand_from_params(params["hand"])
        e, grasps = examples_from_tables(Path(p["tables_dir"]), Path(p["renders_dir"]), int(p["input_size"]), base)
        views = tables.read_table(Path(p["renders_dir"]) / "views.parquet")
        splats = tables.read_table(Path(p["splats_dir"]) / "splats.parquet")
        hand, objects = load_models(splats, Path(p["hand_ply"]), asset, base)
    except (FileNotFoundError, ValueError) as exc:
        raise SystemExit(f"train failed: {exc}") from None
    split = split_examples(e, grasps, p["zeroshot_family"])
    if not split.train:
        raise SystemExit("train failed: no grasp of a training-split object has an input view")
    model, choice = build_model(e, split.train, checkpoint or None, int(p["stride"]), seed=int(p["seed"]))
    inputs = cached_inputs(model, e.images, choice.frozen)[split.train]
    s = settings_from(p)
    train_e = e.subset(split.train)
    grasp_views = load_grasp_views(views, train_e.grasp_ids, s.render_size, base) if s.photometric else None
    with Live(dir=str(Path(p["live_dir"]) / p["variant"]), save_dvc_exp=False, dvcyaml=None) as live:
        history = train(model, train_e, inputs, grasp_views, hand, objects, HandLayer(asset), s,
                        out / "checkpoint.pt", live, cached=choice.frozen)
    save_torch(out / "model.pt", model.state_dict())
    info = {"variant": p["variant"], "backbone": dataclasses.asdict(choice), "train_grasps": len(split.train),
            "settings": dataclasses.asdict(s), "input_size": int(p["input_size"]), "stride": int(p["stride"]),
            "final": history[-1] if history else {}}
    atomic.write_text(out / "info.json", json.dumps(info, indent=2, sort_keys=True) + "\n")
    log.info("train %s: %d grasps, backbone %s, final loss %.4g", p["variant"], len(split.train), choice.kind,
             history[-1]["total"] if history else float("nan"))


if __name__ == "__main__":
    main()
