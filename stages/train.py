"""Train one named variant of the grasp regressor once per seed (MANO losses, then the photometric loss through
3DGS), keeping each seed's epoch with the lowest validation MJE."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from pipeline.core import atomic
from pipeline.core.cli import open_stage, run
from pipeline.hand import load_hand
from pipeline.model.train import save_torch
from pipeline.steps.train import Trained, train_variant

log = logging.getLogger("grasplat.train")


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("train", __doc__, argv, shared=("hand", "variants"))
    section, hand_params, variants = stage.section, stage.params["hand"], stage.params["variants"]
    if section.variant not in variants:
        raise SystemExit(f"train failed: train.variant {section.variant!r} is not one of params.yaml's variants "
                         f"({', '.join(variants)})")
    def write(seed: int, trained: Trained) -> None:
        out = section.models_dir / section.variant / f"seed-{seed}"
        save_torch(out / "model.pt", trained.state)
        atomic.write_text(out / "info.json", json.dumps(trained.info, indent=2, sort_keys=True) + "\n")
        info = trained.info
        log.info("train %s seed %d: %d grasps in %d images, backbone %s, kept epoch %d (%s%s)", section.variant,
                 seed, info["train_grasps"], info["train_images"], info["backbone"]["kind"], info["kept_epoch"],
                 info["kept_by"], f": {info['kept']['val/mje_cm']:.2f} cm" if "val/mje_cm" in info["kept"] else "")

    with stage.failing(FileNotFoundError, ValueError):
        asset = load_hand(hand_params.model, cache=hand_params.cache_npz)
        train_variant(asset, section, section.variant, variants[section.variant], Path.cwd(), write)

if __name__ == "__main__":
    run(main, "train")
