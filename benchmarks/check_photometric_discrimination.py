"""Does L_img tell the ground-truth grasp from a wrong one? On a run's grasp views (the fitted hand and object
3DGS models against the rendered grasp images), the share of views where the ground-truth grasp's L_img is
below that of the same grasp moved 1 cm, turned 15 degrees about the wrist, replaced by the training mean grasp,
and of the object with no hand, for each render size and crop in the grid (the bar: at least 95% for each
perturbation, 100% for no hand). Baseline (same run): the whole view at the training render size, without crop.
Run after `dvc repro` (it reads params.yaml's paths): `python -m benchmarks.check_photometric_discrimination
[--sizes 48 64 96] [--margins none 0.1 0.25] [--grasps 40]`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pipeline.core import tables
from pipeline.core.params import load_settings
from pipeline.hand import HandLayer, load_hand
from pipeline.model.data import load_grasp_views
from pipeline.model.experiment import examples_from_tables, load_models, mean_grasp, split_examples
from pipeline.model.photometric import PERTURBATIONS, discrimination


def _shares(losses: dict[str, np.ndarray]) -> dict[str, float]:
    return {name: float((losses["ground_truth"] < losses[name]).mean()) for name in PERTURBATIONS}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[48, 64, 96])
    parser.add_argument("--margins", nargs="+", default=["none", "0.1", "0.25"])
    parser.add_argument("--grasps", type=int, default=40, help="grasps checked (all their views), spread over objects")
    args = parser.parse_args()
    params = load_settings(("hand", "train"), [])
    train, base = params["train"], Path.cwd()
    asset = load_hand(params["hand"].model, cache=params["hand"].cache_npz)
    layer = HandLayer(asset)
    e, grasps = examples_from_tables(train.tables_dir, train.renders_dir, 64, base)
    splats = tables.read_table(train.splats_dir / "splats.parquet")
    hand, objects = load_models(splats, train.hand_ply, asset, base)
    split = split_examples(e, grasps, train.zeroshot_family)
    mean = mean_grasp(e, split.train, layer, 1)
    index = [i for i in range(len(e)) if e.object_ids[i] in objects]
    index = index[:: max(1, len(index) // args.grasps)][:args.grasps]
    views_table = tables.read_table(train.renders_dir / "views.parquet")
    print(f"{len(index)} grasps of {len({e.object_ids[i] for i in index})} objects; share of views where the "
          "ground truth's L_img is lowest")
    print(f"{'size':>5} {'crop margin':>11} {'views':>6} " + " ".join(f"{name:>15}" for name in PERTURBATIONS))
    for size in args.sizes:
        for margin in args.margins:
            crop = None if margin == "none" else float(margin)
            views = load_grasp_views(views_table, [e.grasp_ids[i] for i in index], size, base, crop)
            shares = _shares(discrimination(e, index, views, hand, objects, layer, mean, train.backend))
            count = sum(len(views.images[e.grasp_ids[i]]) for i in index)
            print(f"{size:>5} {margin:>11} {count:>6} " + " ".join(f"{shares[n]:>15.3f}" for n in PERTURBATIONS),
                  flush=True)
    print("bar: >= 0.95 for each perturbation, 1.000 for no_hand")


if __name__ == "__main__":
    main()
