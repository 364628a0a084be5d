"""The evaluate stage's work: every seed of a trained variant and the two baselines (the training-set mean grasp,
and retrieval of the nearest training image by the same backbone's features) on the test and zero-shot sets, as
predictions and metrics (per seed, their mean and spread over seeds, and per shape family)."""

from __future__ import annotations

import json
import platform
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch

from pipeline.core.config import Train
from pipeline.hand import HandAsset, HandLayer
from pipeline.model.experiment import (
    ERRORS,
    build_model,
    cached_inputs,
    examples_from_tables,
    mean_grasp,
    predict,
    predictions_table,
    retrieval,
    score_rows,
    split_examples,
    summary,
)
from pipeline.model.feature_cache import cache_dir
from pipeline.model.head import HeadConfig


def _seed_dirs(model_dir: Path) -> list[tuple[int, Path]]:
    """(seed, folder) of every trained seed of a variant, by seed."""
    found = sorted((int(d.name.split("-", 1)[1]), d) for d in model_dir.glob("seed-*") if (d / "info.json").is_file())
    if not found:
        raise FileNotFoundError(f"no trained seed in {model_dir} (run dvc repro train@{model_dir.name})")
    return found


def over_seeds(per_seed: dict[int, dict]) -> dict:
    """Per method/split: the mean and the standard deviation over seeds of each error."""
    keys = sorted({k for results in per_seed.values() for k in results})
    out = {}
    for key in keys:
        runs = [results[key] for results in per_seed.values() if key in results]
        out[key] = {"seeds": len(runs), "grasps": runs[0]["grasps"],
                    **{f"{name}_mean": float(np.mean([r[name] for r in runs])) for name in ERRORS},
                    **{f"{name}_sd": float(np.std([r[name] for r in runs], ddof=1)) if len(runs) > 1
                       else float("nan") for name in ERRORS}}
    return out


def evaluate_variant(asset: HandAsset, section: Train, name: str, base: Path) -> tuple[pa.Table, dict]:
    """The predictions table and metrics of every seed of variant name (trained into section.models_dir/name);
    raises FileNotFoundError or ValueError on missing inputs."""
    seeds = _seed_dirs(section.models_dir / name)
    info = json.loads((seeds[0][1] / "info.json").read_text())
    e, grasps = examples_from_tables(section.tables_dir, section.renders_dir, info["input_size"], base)
    split, layer = split_examples(e, grasps, section.zeroshot_family, info["train_objects"]), HandLayer(asset)
    rows, timing, per_seed, features = [], {}, {}, None
    for seed, folder in seeds:
        info = json.loads((folder / "info.json").read_text())
        kind = "small" if info["backbone"]["kind"] == "small" else "pretrained"
        model, choice = build_model(e, split.train, kind, section.dinov2_checkpoint or None, info["stride"],
                                    HeadConfig(**info["head"]), seed, section.dvt_checkpoint or None)
        model.load_learned_state(torch.load(folder / "model.pt", map_location="cpu", weights_only=True))
        model.eval()
        if features is None or not choice.frozen:
            features = cached_inputs(model, e.images, True, cache=cache_dir(base) if choice.frozen else None)
        inputs = features if choice.frozen else e.images
        seed_rows = []
        for split_name, index in (("test", split.test), ("zeroshot", split.zeroshot)):
            if not index:
                continue
            pred, timing[f"{split_name}/seed-{seed}"] = predict(model, inputs[index], choice.frozen)
            seed_rows += score_rows("model", name, seed, e, index, split_name, pred, layer)
            seed_rows += score_rows("mean", name, seed, e, index, split_name,
                                    mean_grasp(e, split.train, layer, len(index)), layer)
            seed_rows += score_rows("retrieval", name, seed, e, index, split_name,
                                    retrieval(e, split.train, index, features, layer), layer)
        rows += seed_rows
        per_seed[seed] = summary(seed_rows)
    table = predictions_table(rows)
    metrics = {"variant": name, "backbone": choice.description, "seeds": [s for s, _ in seeds],
               "results": over_seeds(per_seed), "per_seed": {str(k): v for k, v in per_seed.items()},
               "per_family": summary(rows, ("method", "split", "family")),
               "inference_s_per_image_median": timing,
               "device": f"cpu ({platform.processor() or platform.machine()}, {torch.get_num_threads()} threads)"}
    return table, metrics
