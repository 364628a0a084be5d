"""Evaluate a trained variant and the two baselines on the test and zero-shot sets: predictions and metrics."""

from __future__ import annotations

import json
import logging
import platform
from pathlib import Path

import torch

from pipeline import atomic, tables
from pipeline.hand import HandLayer
from pipeline.model.experiment import (build_model, cached_inputs, examples_from_tables, mean_grasp, predict,
                                       predictions_table, retrieval, score_rows, split_examples, summary)
from stages._cli import backbone_files, hand_from_params, stage_params

log = logging.getLogger("grasplat.evaluate")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("evaluate", __doc__, argv, shared=("hand", "train"))
    p, t, base = params["evaluate"], params["train"], Path.cwd()
    variant = p["variant"]
    model_dir = Path(t["models_dir"]) / variant
    try:
        asset = hand_from_params(params["hand"])
        info = json.loads((model_dir / "info.json").read_text())
        e, grasps = examples_from_tables(Path(t["tables_dir"]), Path(t["renders_dir"]), info["input_size"], base)
        state = torch.load(model_dir / "model.pt", map_location="cpu", weights_only=True)
    except (FileNotFoundError, ValueError) as exc:
        raise SystemExit(f"evaluate failed: {exc}") from None
    split = split_examples(e, grasps, t["zeroshot_family"])
    dinov2, dvt = backbone_files(t)
    try:
        model, choice = build_model(e, split.train, dinov2, info["stride"], denoiser=dvt)
    except ValueError as exc:
        raise SystemExit(f"evaluate failed: {exc}") from None
    model.load_state_dict(state)
    model.eval()
    layer = HandLayer(asset)
    inputs = cached_inputs(model, e.images, choice.frozen)
    with torch.no_grad():
        feats = inputs if choice.frozen else torch.cat([model.backbone(e.images[i:i + 16])
                                                        for i in range(0, len(e), 16)])
    rows, timing = [], {}
    for name, index in (("test", split.test), ("zeroshot", split.zeroshot)):
        if not index:
            continue
        pred, seconds = predict(model, inputs[index], choice.frozen)
        timing[name] = seconds
        rows += score_rows("model", variant, e, index, name, pred, layer)
        rows += score_rows("mean", variant, e, index, name, mean_grasp(e, split.train, layer, len(index)), layer)
        rows += score_rows("retrieval", variant, e, index, name, retrieval(e, split.train, index, feats, layer),
                           layer)
    table = predictions_table(rows)
    tables.write_table(table, Path(p["predictions_dir"]) / f"{variant}.parquet")
    metrics = {"variant": variant, "backbone": choice.description, "results": summary(table.to_pylist()),
               "inference_s_per_image_median": timing, "device": f"cpu ({platform.processor() or platform.machine()}, "
                                                               f"{torch.get_num_threads()} threads)"}
    atomic.write_text(Path(p["metrics_dir"]) / f"{variant}.json", json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    for key, value in metrics["results"].items():
        log.info("%s %s: MJE %.2f cm, RRE %.1f deg, translation %.2f cm over %d grasps", variant, key,
                 value["mje_cm"], value["rre_deg"], value["transl_cm"], value["grasps"])


if __name__ == "__main__":
    main()
