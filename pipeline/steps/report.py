"""The report stage's work: the page of a run, its sections, with the images the report renders itself."""

from __future__ import annotations

import logging
from pathlib import Path

import mujoco
import pyarrow as pa

from pipeline.core.views import read_pngs
from pipeline.hand import HandAsset
from pipeline.handsplat.model import from_splats
from pipeline.report import page, renders, sections
from pipeline.report.inputs import RunOutputs
from pipeline.sim.runner import GraspToTest, TrialRunner, from_predictions, ground_truth, load_parts
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol
from pipeline.splat.gaussians import Gaussians
from pipeline.splat.ply import PlyError, read_ply

log = logging.getLogger("grasplat.report")
RENDER_ERRORS = (RuntimeError, ImportError, OSError, PlyError, mujoco.FatalError)


def _grasps(run: RunOutputs, variant: str) -> tuple[dict[str, GraspToTest], dict[str, GraspToTest]]:
    """Ground-truth grasps and the variant model's predictions of its first seed (object frame), by grasp id."""
    grasps, views = pa.Table.from_pylist(run.grasps), pa.Table.from_pylist(run.views)
    truth = {g.grasp_id: g for g in ground_truth(grasps)} if run.grasps else {}
    rows = run.predictions.get(variant, [])
    predicted = from_predictions(pa.Table.from_pylist(rows), grasps, views, ("model",), True) if rows else []
    return truth, {g.grasp_id: g for g in predicted}


def choose_grasps(objects: list[dict], truth: dict[str, GraspToTest], predicted: dict[str, GraspToTest]
                  ) -> dict[str, str]:
    """Per object, the grasp its gallery shows: the first one with a prediction, else its first."""
    out = {}
    for obj in objects:
        mine = sorted(k for k, g in truth.items() if g.object_id == obj["object_id"])
        if mine:
            out[obj["object_id"]] = next((k for k in mine if k in predicted), mine[0])
    return out


TURNTABLE_FRAMES = 12  # frames of each gallery grasp's 3DGS turntable (an animated PNG: 36 KB at 128 px here)


def gallery_renders(run: RunOutputs, asset: HandAsset, hand_ply: Path, chosen: dict[str, str], truth: dict,
                    predicted: dict, base: Path, backend: str, turntable: int = 0) -> tuple[dict[str, list], str]:
    """The chosen grasps (and their predictions) rendered from 3DGS per object (with turntable frames, also as
    turntables: renders.grasp_renders), and a note on what failed."""
    try:
        hand = from_splats(read_ply(hand_ply), asset)
    except (PlyError, OSError) as exc:
        return {}, f"No 3DGS grasp renders: the hand model {hand_ply} could not be read ({exc})."
    plys = {s["object_id"]: base / s["ply_path"] for s in run.splats}
    first_view = {}
    for v in sorted(run.views, key=lambda v: v["view_id"]):
        if v["kind"] == "grasp":
            first_view.setdefault(v["grasp_id"], v)
    out, failed = {}, []
    for oid, gid in chosen.items():
        if oid not in plys or gid not in first_view:
            continue
        cases = [(truth[gid], "ground truth (3DGS)")] + ([(predicted[gid], "predicted (3DGS)")] if gid in predicted
                                                          else [])
        try:
            obj = Gaussians.from_splats(read_ply(plys[oid]))
            out[oid] = renders.grasp_renders(asset, hand, obj, first_view[gid], cases, base, backend, turntable)
        except RENDER_ERRORS as exc:
            log.warning("report: no 3DGS renders of %s (%s)", oid, exc)
            failed.append(f"{oid}: {exc}")
    return out, ("3DGS grasp renders failed for " + "; ".join(failed)) if failed else ""


def snapshot_cases(run: RunOutputs, truth: dict, predicted: dict, variant: str, count: int, base: Path) -> list:
    """Up to count (grasp, parts, hand, caption): per hand, a ground-truth success and a failure of the
    variant's model, from the test split first."""
    parts = {r["object_id"]: r for r in run.collision}
    order = sorted(run.trials, key=lambda t: (t["split"] != "test", t["grasp_id"]))
    picks = []
    for hand in sections.HANDS:
        for method, wanted in (("ground_truth", True), ("model", False)):
            source = truth if method == "ground_truth" else predicted
            trial = next((t for t in order if t["hand"] == hand and t["method"] == method and
                          t["variant"] in ("ground_truth", variant) and t["contact_success"] == wanted and
                          t["grasp_id"] in source and t["object_id"] in parts), None)
            if trial is not None:
                caption = f"{hand}: {trial['variant']}/{method} {trial['grasp_id']} ({trial['failure'] or 'success'})"
                picks.append((source[trial["grasp_id"]], load_parts(parts[trial["object_id"]], base), hand, caption))
    return picks[:count]


def gallery_objects(objects: list[dict], count: int) -> list[dict]:
    """At most count objects for the gallery, the test and zero-shot ones first, in id order."""
    picked = sorted(objects, key=lambda o: (o["split"] == "train", o["object_id"]))[:max(0, count)]
    return sorted(picked, key=lambda o: o["object_id"])


def gallery_pngs(views: list[dict], grasp_ids: set[str], base: Path) -> dict[str, bytes]:
    """view id -> RGB PNG bytes of the input and grasp views of grasp_ids."""
    rows = [v for v in views if v["grasp_id"] in grasp_ids and v["kind"] in ("input", "grasp")]
    return dict(zip((v["view_id"] for v in rows), read_pngs(rows, base), strict=True))


def report_html(run: RunOutputs, asset: HandAsset, hand_dir: Path, sheet_dirs: list[Path], base: Path,
                baselines_from: str, snapshots: int, physics: Physics, protocol: Protocol,
                backend: str = "auto", gallery: int = 24, study: dict | None = None, turntable: int = 0) -> str:
    """The whole self-contained report page; its gallery shows at most gallery objects; with study (the study's
    published Table I), a section with the study's results beside this run's."""
    truth, predicted = _grasps(run, baselines_from)
    shown = gallery_objects(run.objects, gallery)
    chosen = choose_grasps(shown, truth, predicted)
    grasp_images, note = gallery_renders(run, asset, hand_dir / "hand.ply", chosen, truth, predicted, base, backend,
                                         turntable)
    sheets = {o["object_id"]: d / f"{o['object_id']}.png" for d in sheet_dirs for o in shown
              if (d / f"{o['object_id']}.png").is_file()}
    try:
        shots = renders.trial_snapshots(TrialRunner(asset, physics, protocol),
                                        snapshot_cases(run, truth, predicted, baselines_from, snapshots, base))
        shot_note = ""
    except RENDER_ERRORS as exc:
        log.warning("report: no trial snapshots, MuJoCo could not render (%s)", exc)
        shots, shot_note = [], f"<p class=\"note\">No trial snapshots: MuJoCo could not render ({page.text(exc)}).</p>"
    hand_images = [(hand_dir / "side_by_side.png", "held-out hand views: ground truth / 3DGS"),
                   (hand_dir / "grasp_check.png", "grasp views: ground truth / hand + object 3DGS")]
    figures = sections.gallery_section(shown, run.views, run.splats, sheets, chosen, grasp_images,
                                       gallery_pngs(run.views, set(chosen.values()), base))
    if len(shown) < len(run.objects):
        cap = f"{len(shown)} of {len(run.objects)} objects (report.gallery_objects)"
        figures = f'<p class="note">{cap}.</p>' + figures
    return page.document("grasplat report", [
        ("dataset", "Dataset", sections.dataset_section(run.objects, run.grasps, run.views, run.rejects)),
        ("gallery", "Gallery", (f"<p class=\"note\">{page.text(note)}</p>" if note else "") + figures),
        ("hand", "Hand model", sections.hand_section(run.hand_fit, run.grasp_check, hand_images)),
        ("training", "Training curves", sections.training_section(run.curves)),
        ("results", "Results (Table I)", sections.results_section(run.metrics, run.simulate, baselines_from,
                                                                   run.table1)),
        ("curve", "Learning curve", sections.learning_curve_section(run.table1)),
        ("simulation", "Simulation", sections.simulation_section(run.trials, shots) + shot_note),
        *([("study", "The study", sections.study_section(study))] if study is not None else []),
    ])

