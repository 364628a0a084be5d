"""Grasp synthesis on real and scan-like meshes: per object and over all, the share of attempt slots that end with
a grasp passing the geometric checks and the MuJoCo trial (MANO-capsule hand, hold rule), as synthesize keeps them.

Objects: the GraspXL example's meshes (`../shared/fixtures/graspxl_example`, read in place, when present) and
scan-like meshes (`pipeline.objects.scan_like`: remeshed to 4 mm edges, 0.5 mm normal noise, open base, three
holes) of families with thin parts and handles. Baseline (same run): the same families' clean generated meshes.
Run: `python -m benchmarks.bench_scan_synthesis [--attempts 5] [--scan-like mug_003 pot_006 ...] [--graspxl ROOT]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import torch
import trimesh

from pipeline.grasp.optimize import GraspModel
from pipeline.grasp.surface import ObjectSurface
from pipeline.grasp.synthesize import SynthSettings, final_tries, synthesize_grasps
from pipeline.grasp.target import GraspObject, load_grasp_object
from pipeline.hand import load_hand
from pipeline.ingest import graspxl
from pipeline.objects.scan_like import clean_surface, scan_like
from pipeline.sim.validation import TrialCheck

FIXTURE = Path(__file__).resolve().parents[2] / "shared" / "fixtures" / "graspxl_example"
SCAN_LIKE = ("mug_003", "pot_006", "spray_008", "bottle_002", "bowl_007", "torus_005")


def _grasp_object(object_id: str, mesh: trimesh.Trimesh) -> GraspObject:
    return GraspObject(object_id, ObjectSurface(mesh.vertices, mesh.faces), mesh, np.full(3, 0.7))


def pass_rate(model: GraspModel, obj: GraspObject, settings: SynthSettings, check: TrialCheck) -> tuple[int, int]:
    """(slots with a passing final try, slots) for one object, with the trial as the synthesiser's validator."""
    checked = dataclasses.replace(settings, validate=check(obj))
    finals = final_tries(synthesize_grasps(model, obj.surface, float(obj.surface.vertices[:, 2].min()), checked))
    return sum(t.quality.passed for t in finals), max(settings.attempts, len(finals))


def _report(name: str, model: GraspModel, objects: list[GraspObject], settings: SynthSettings,
            check: TrialCheck) -> float:
    passed = slots = 0
    for obj in objects:
        start = time.perf_counter()
        p, n = pass_rate(model, obj, settings, check)
        passed, slots = passed + p, slots + n
        print(f"  {name:>9} {obj.object_id:<36} {p}/{n} slots pass  ({time.perf_counter() - start:.0f} s, "
              f"{len(obj.surface.faces)} faces)", flush=True)
    print(f"{name}: {passed}/{slots} = {passed / slots:.0%} of slots")
    return passed / slots


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=5)
    parser.add_argument("--retries", type=int, default=SynthSettings.retries, help="retries of a failed attempt")
    parser.add_argument("--scan-like", nargs="+", default=list(SCAN_LIKE))
    parser.add_argument("--graspxl", type=Path, default=FIXTURE, help="a GraspXL-layout root of real meshes to add "
                        "(none when it is not a folder)")
    args = parser.parse_args()
    torch.set_num_threads(1)  # as the synthesize stage runs each object
    asset = load_hand(None)
    model, check = GraspModel(asset), TrialCheck(asset, rule="hold")
    settings = SynthSettings(attempts=args.attempts, retries=args.retries)
    real = [load_grasp_object(e.object_id, e.mesh_path) for e in graspxl.find_objects(args.graspxl)[0]] \
        if args.graspxl.is_dir() else []
    scans = real + [_grasp_object(f"{i}_scan", scan_like(i, 0)) for i in args.scan_like]
    print(f"hand: {asset.name}; {len(real)} GraspXL example meshes, {len(args.scan_like)} scan-like meshes")
    baseline = _report("clean", model, [_grasp_object(i, clean_surface(i, 0)) for i in args.scan_like], settings, check)
    rate = _report("scan", model, scans, settings, check)
    print(f"scan-like pass rate {rate:.0%} against clean {baseline:.0%}: ratio {rate / baseline:.2f} "
          "(bar: 70% of slots)")


if __name__ == "__main__":
    main()
