"""Grasp synthesis speed on the embedded default objects, seconds per grasp on this CPU.

Baseline (same run): the same first tries optimised one at a time instead of as one batch.
Run: `python -m benchmarks.bench_grasp_synthesis [--objects 6]`.
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import torch
import trimesh

from benchmarks.rounds import load_line, medians
from pipeline.grasp.optimize import GraspModel, GraspSettings, optimise
from pipeline.grasp.surface import ObjectSurface
from pipeline.grasp.synthesize import SynthSettings, final_tries, placements, synthesize_grasps
from pipeline.hand import load_hand
from pipeline.objects.catalog import generate_object, object_ids


def _one_at_a_time(model: GraspModel, surface: ObjectSurface, first: list, table: float, grasp: GraspSettings) -> None:
    """The first tries optimised one by one (the baseline)."""
    for placement in first:
        optimise(model, surface, [placement], table, grasp)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--objects", type=int, default=6)
    parser.add_argument("--attempts", type=int, default=SynthSettings.attempts, help="attempt slots per object")
    parser.add_argument("--retries", type=int, default=SynthSettings.retries, help="retries of a failed attempt")
    parser.add_argument("--steps", type=int, default=GraspSettings.steps, help="optimiser steps per grasp")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds of the first tries")
    args = parser.parse_args()
    grasp = GraspSettings(steps=args.steps)
    settings = SynthSettings(attempts=args.attempts, retries=args.retries, grasp=grasp)
    model = GraspModel(load_hand(None))
    print(f"hand: {model.asset.name}, torch threads {torch.get_num_threads()}; {load_line(args.rounds)}")
    total = grasps = passed = 0.0
    batched = single = 0.0
    for object_id in object_ids(args.objects):
        mesh, _ = generate_object(object_id, 0, 16)
        tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        tm.merge_vertices(merge_tex=True, merge_norm=True)
        surface, table = ObjectSurface(tm.vertices, tm.faces), float(tm.vertices[:, 2].min())
        start = time.perf_counter()
        finals = final_tries(synthesize_grasps(model, surface, table, settings))
        total += time.perf_counter() - start
        grasps += len(finals)
        passed += sum(t.quality.passed for t in finals)
        first = [p for _, p in list(placements(model, surface, table, 12))[:5]]
        seconds = medians({"batched": partial(optimise, model, surface, first, table, grasp),
                           "single": partial(_one_at_a_time, model, surface, first, table, grasp)}, args.rounds)
        batched, single = batched + seconds["batched"], single + seconds["single"]
    print(f"full synthesis (with retries): {total / grasps:.2f} s per grasp, {passed / grasps:.0%} of attempts pass")
    print(f"first tries: batched {batched:.1f} s, one at a time {single:.1f} s, speed-up {single / batched:.1f}x")


if __name__ == "__main__":
    main()
