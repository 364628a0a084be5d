"""Grasp trials per second (per process) with Menagerie's Shadow and Allegro hands, retargeting included, on
primitive and decomposed objects; with their success rates and retargeting residuals.

Baseline (same run): the same trials with the scene compiled afresh for every grasp, as a per-grasp scene
builder would, instead of once per object and hand. Needs a run's tables and collision parts
(`dvc repro collision`) and a copy of mujoco_menagerie.
Run: `python -m benchmarks.bench_robot_trials --menagerie ../shared/fixtures/menagerie`.
"""

from __future__ import annotations

import argparse
from functools import partial
from pathlib import Path

import numpy as np

from benchmarks.bench_trials import object_groups, trial_cases
from benchmarks.rounds import load_line, medians
from pipeline.hand import load_hand
from pipeline.sim.hands import ROBOTS
from pipeline.sim.runner import TrialRunner
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol


def _run(runner: TrialRunner, cases: list, hand: str, recompile: bool) -> list:
    """The results of cases with hand; recompile: a new parts list (a new scene) each."""
    return [runner.trial(g, list(parts) if recompile else parts, depth, hand) for g, parts, depth in cases]


def _by_object(cases: list) -> list:
    """cases with the grasps of one object sharing one parts list, in object order."""
    shared: dict[str, list] = {}
    out = [(g, shared.setdefault(g.object_id, parts), depth) for g, parts, depth in cases]
    return sorted(out, key=lambda case: case[0].object_id)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables", type=Path, default=Path("data/tables"))
    parser.add_argument("--collision", type=Path, default=Path("data/collision"))
    parser.add_argument("--menagerie", type=Path, required=True, help="a mujoco_menagerie copy")
    parser.add_argument("--hands", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    asset, cases = load_hand(None), trial_cases(args.tables, args.collision)
    print(load_line(args.rounds))
    for kind, group in object_groups(cases, args.collision):
        group = _by_object(group)
        for hand in args.hands:
            runner = TrialRunner(asset, Physics(), Protocol(), menagerie_root=args.menagerie)
            seconds = medians({"fast": partial(_run, runner, group, hand, False),
                               "slow": partial(_run, runner, group, hand, True)}, args.rounds)
            fast, slow = len(group) / seconds["fast"], len(group) / seconds["slow"]
            results = _run(runner, group, hand, recompile=False)
            contact = sum(r.contact_success for r in results) / len(results)
            hold = sum(r.hold_success for r in results) / len(results)
            residual = 1000 * float(np.median([r.retarget_residual_m for r in results]))
            print(f"{kind:10s} {hand:8s} {len(group):3d} trials: {fast:6.1f}/s with a scene per object, "
                  f"{slow:6.1f}/s compiling per grasp (baseline): {fast / slow:.2f}x; contact rule "
                  f"{100 * contact:5.1f}%, hold rule {100 * hold:5.1f}%, median fingertip residual {residual:.1f} mm")


if __name__ == "__main__":
    main()
