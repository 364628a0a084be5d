"""The evaluate stage's work: a trained variant and the two baselines (the training-set mean grasp, and retrieval
of the nearest training image by backbone feature) on the test and zero-shot sets, as predictions and metrics."""

from __future__ import annotations

import json
import platform
from pathlib import Path

import pyarrow as pa
import torch

from pipeline.core.config import Train
from pipeline.hand import HandAsset, HandLayer
from pipeline.model.experiment import (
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


def evaluate_variant(asset: HandAsset, section: Train, name: str, base: Path) -> tuple[pa.Table, dict]:
    """The predictions table and metrics of variant name (trained into section.models_dir/name); raises
    FileNotFoundError or ValueError on missing inputs."""
    model_dir = section.models_dir / name
    info = json.loads((model_dir / "info.json").read_text())
    e, grasps = examples_from_tables(section.tables_dir, section.renders_dir, info["input_size"], base)
    state = torch.load(model_dir / "model.pt", map_location="cpu", weights_only=True)
    split = split_examples(e, grasps, section.zeroshot_family)
    model, choice = build_model(e, split.train, section.dinov2_checkpoint or None, info["stride"],
                                denoiser=section.dvt_checkpoint or None)
    model.load_state_dict(state)
    model.eval()
    layer = HandLayer(asset)
    inputs = cached_inputs(model, e.images, choice.frozen)
    with torch.no_grad():
        feats = inputs if choice.frozen else torch.cat([model.backbone(e.images[i:i + 16])
                                                        for i in range(0, len(e), 16)])
    rows, timing = [], {}
    for split_name, index in (("test", split.test), ("zeroshot", split.zeroshot)):
        if not index:
            continue
        pred, seconds = predict(model, inputs[index], choice.frozen)
        timing[split_name] = seconds
        rows += score_rows("model", name, e, index, split_name, pred, layer)
        rows += score_rows("mean", name, e, index, split_name, mean_grasp(e, split.train, layer, len(index)), layer)
        rows += score_rows("retrieval", name, e, index, split_name, retrieval(e, split.train, index, feats, layer),
                           layer)
    table = predictions_table(rows)
    metrics = {"variant": name, "backbone": choice.description, "results": summary(table.to_pylist()),
               "inference_s_per_image_median": timing, "device": f"cpu ({platform.processor() or platform.machine()}, "
                                                               f"{torch.get_num_threads()} threads)"}
    return table, metrics
