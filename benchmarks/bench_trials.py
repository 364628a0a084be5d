"""Grasp trials per second (per process) on primitive and decomposed objects, and a friction sweep.

Baseline (same run): the same trials without the early exit (the six holds run even when fewer than two
fingers touch), in rounds alternating with them (benchmarks.rounds). Needs the embedded default's tables and
collision parts (`dvc repro collision`).
Run: `python -m benchmarks.bench_trials [--frictions 0.5 1.0 1.5 2.0 3.0] [--rounds 3]`.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Iterator
from functools import partial
from pathlib import Path

from benchmarks.rounds import load_line, medians
from pipeline.core import meshes, tables
from pipeline.hand import load_hand
from pipeline.sim.hands import BUILT_IN
from pipeline.sim.runner import MeshDepth, TrialRunner, ground_truth, load_parts
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol


def trial_cases(tables_dir: Path, collision_dir: Path) -> dict[str, list]:
    """(grasp, parts, depth) of every ground-truth grasp, split into primitive (hull) and decomposed objects."""
    objects = {o["object_id"]: o for o in tables.read_table(tables_dir / "objects.parquet").to_pylist()}
    rows = {r["object_id"]: r for r in tables.read_table(collision_dir / "collision.parquet").to_pylist()}
    out: dict[str, list] = {"primitive": [], "decomposed": []}
    for g in ground_truth(tables.read_table(tables_dir / "grasps.parquet")):
        row = rows[g.object_id]
        mesh = meshes.load_object_mesh(objects[g.object_id], Path.cwd())
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
        out["primitive" if row["method"] == "hull" else "decomposed"].append((g, load_parts(row, Path.cwd()),
                                                                             MeshDepth(mesh)))
    return out


def object_groups(cases: dict[str, list], collision_dir: Path) -> Iterator[tuple[str, list]]:
    """The non-empty (kind, cases) of trial_cases, saying which kind has no objects."""
    for kind, group in cases.items():
        if group:
            yield kind, group
        else:
            print(f"{kind:10s} no such objects in {collision_dir}")


def _run(runner: TrialRunner, cases: list, hand: str) -> list:
    return [runner.trial(g, parts, depth, hand) for g, parts, depth in cases]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables", type=Path, default=Path("data/tables"))
    parser.add_argument("--collision", type=Path, default=Path("data/collision"))
    parser.add_argument("--frictions", type=float, nargs="+", default=[0.5, 1.0, 1.5, 2.0, 3.0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    hand, cases = load_hand(None), trial_cases(args.tables, args.collision)
    print(load_line(args.rounds))
    fast_runner = TrialRunner(hand, Physics(), Protocol())
    slow_runner = TrialRunner(hand, Physics(), Protocol(early_exit=False))
    for kind, group in object_groups(cases, args.collision):
        for name in BUILT_IN:
            seconds = medians({"fast": partial(_run, fast_runner, group, name),
                               "slow": partial(_run, slow_runner, group, name)}, args.rounds)
            fast, slow = len(group) / seconds["fast"], len(group) / seconds["slow"]
            print(f"{kind:10s} {name:12s} {len(group):3d} trials: {fast:6.1f}/s with early exit, "
                  f"{slow:6.1f}/s without (baseline): {fast / slow:.2f}x")
    everything = cases["primitive"] + cases["decomposed"]
    for friction in args.frictions:
        runner = TrialRunner(hand, dataclasses.replace(Physics(), friction=friction), Protocol())
        for name in BUILT_IN:
            results = _run(runner, everything, name)
            contact = sum(r.contact_success for r in results) / len(results)
            hold = sum(r.hold_success for r in results) / len(results)
            print(f"friction {friction:3.1f} {name:12s}: contact rule {100 * contact:5.1f}%, hold rule "
                  f"{100 * hold:5.1f}% of {len(results)} ground-truth grasps")


if __name__ == "__main__":
    main()
