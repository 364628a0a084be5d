"""The report's sections, each built from plain rows (dicts) and paths the report stage has read."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from pipeline.report import charts
from pipeline.report.page import image, number, table, text
from pipeline.sim.hands import HANDS as TRIAL_HANDS
from pipeline.sim.hands import MANO_CAPSULE, SOFTHAND

# Table I of the paper (its GraspXL-derived dataset and YCB, IsaacGym with the QB SoftHand, contact rule).
PAPER_TABLE_I = [  # method, grasp accuracy %, MJE cm, RRE deg, translation cm, YCB grasp accuracy %, time s
    ("GANHand", 37.1, 2.22, 16.23, 7.38, 26.3, 0.26),
    ("Affordance Diffusion", 34.2, 2.11, 16.03, 7.00, 0.0, 0.83),
    ("GraspLAT (ours)", 61.4, 1.58, 15.15, 5.23, 63.2, 0.38),
    ("GraspLAT, 224x224 input", 60.0, 1.59, 15.43, 5.36, 52.6, 0.13),
    ("GraspLAT, stride 14", 58.5, 1.59, 15.19, 5.26, 47.4, 0.12),
    ("GraspLAT, w/o L_pose and L_transl", 60.1, 1.66, 15.18, 5.60, 62.9, 0.38),
]
HANDS = (SOFTHAND.name, MANO_CAPSULE.name)  # Table I's own columns: the paper's hand's stand-in first
OTHER_HANDS = tuple(name for name in TRIAL_HANDS if name not in HANDS)  # columns of their own when tried


def other_hands(simulate: dict) -> list[str]:
    """The hands beyond HANDS that the simulate metrics (keys variant/method/hand/split) have trials of."""
    tried = {key.split("/")[2] for key in simulate}
    return [hand for hand in OTHER_HANDS if hand in tried]


def dataset_section(objects: list[dict], grasps: list[dict], views: list[dict],
                    rejects: dict[str, list[dict]]) -> str:
    """Objects, grasps and views counted by split and kind, and every reject with its reason."""
    by_split = Counter(o["split"] for o in objects)
    grasp_split = Counter(g["split"] for g in grasps)
    kinds = Counter(v["kind"] for v in views)
    rows = [[f"{name} ({split})", count] for name, counter in (("objects", by_split), ("grasps", grasp_split))
            for split, count in sorted(counter.items())]
    rows += [[f"views: {kind}", count] for kind, count in sorted(kinds.items())]
    sources = ", ".join(f"{s}: {n}" for s, n in sorted(Counter(o["source"] for o in objects).items()))
    out = f"<p>{len(objects)} objects ({text(sources)}), {len(grasps)} grasps, {len(views)} rendered views.</p>"
    out += table(["what", "count"], rows)
    listed = [[stage, r["kind"], r["item"], r["file"], r["reason"]] for stage, rs in sorted(rejects.items())
              for r in rs]
    counts = ", ".join(f"{stage}: {len(rs)}" for stage, rs in sorted(rejects.items()))
    out += f"<h3>Rejects</h3><p>{len(listed)} in all ({text(counts)}).</p>"
    return out + (table(["stage", "kind", "item", "file", "reason"], listed) if listed else "")


def gallery_section(objects: list[dict], views: list[dict], splats: list[dict], sheets: dict[str, Path],
                    chosen: dict[str, str], grasp_renders: dict[str, list[tuple[np.ndarray, str]]],
                    pngs: dict[str, bytes], grasp_views: int = 3) -> str:
    """Per object: the input image and grasp views of its chosen grasp (pngs: view id -> RGB PNG bytes), the
    predicted beside the ground-truth grasp rendered from 3DGS, and its 3DGS renders beside ground truth (PSNR)."""
    psnr = {s["object_id"]: s["psnr"] for s in splats}
    out = []
    for obj in objects:
        oid = obj["object_id"]
        mine = sorted((v for v in views if v["grasp_id"] == chosen.get(oid)), key=lambda v: v["view_id"])
        figures = [image(pngs[v["view_id"]], "input image") for v in mine if v["kind"] == "input"]
        figures += [image(pngs[v["view_id"]], v["view_id"].rsplit("-", 1)[-1]) for v in mine
                    if v["kind"] == "grasp"][:grasp_views]
        figures += [image(img, caption) for img, caption in grasp_renders.get(oid, [])]
        if oid in sheets:
            caption = f"3DGS: ground truth (top) / render (bottom), {number(psnr.get(oid))} dB"
            figures.append(image(sheets[oid], caption))
        grasp = f", grasp {text(chosen[oid])}" if oid in chosen else ""
        out.append(f'<div class="object"><h3>{text(oid)} <span class="note">({text(obj["split"])}, '
                   f'{text(obj["source"])}{grasp})</span></h3>{"".join(figures)}</div>')
    return "".join(out)


def hand_section(hand_fit: list[dict], grasp_check: list[dict], images: list[tuple[Path, str]]) -> str:
    """The bound hand model's held-out PSNR/SSIM and its grasp views re-rendered from 3DGS."""
    rows = [["held-out hand views", len(hand_fit), _mean(hand_fit, "psnr"), _mean(hand_fit, "ssim")],
            ["grasp views (hand + object 3DGS)", len(grasp_check), _mean(grasp_check, "psnr"),
             _mean(grasp_check, "ssim")]]
    figures = "".join(image(path, caption) for path, caption in images if path.exists())
    return table(["renders", "views", "PSNR (dB)", "SSIM"], rows, digits=3) + figures


def _mean(rows: list[dict], key: str) -> float:
    values = [r[key] for r in rows if r[key] is not None and np.isfinite(r[key])]
    return float(np.mean(values)) if values else float("nan")


def _series(terms: dict[str, list[tuple[float, float]]], prefix: str, suffix: str, by_seed: bool) -> list[dict]:
    """Chart rows of every curve named prefix...suffix, labelled by its seed (by_seed) or its last name part."""
    return [{"step": x, "value": v, "series": name.split("/")[0] if by_seed else name.rsplit("/", 1)[1]}
            for name, points in sorted(terms.items()) if name.startswith(prefix) and name.endswith(suffix)
            for x, v in points if np.isfinite(v)]


def training_section(curves: dict[str, dict[str, list[tuple[float, float]]]]) -> str:
    """Per variant: the first seed's loss terms against the step (log scale), every seed's validation MJE and
    L_img, and the gradient-norm share of each loss part."""
    out = []
    for variant, terms in sorted(curves.items()):
        seeds = sorted({name.split("/")[0] for name in terms if name.startswith("seed-")})
        if not seeds:
            continue
        train = _series(terms, f"{seeds[0]}/train/", "", False)
        losses = [r for r in train if r["value"] > 0 and r["series"] != "alpha"]
        schedule = [r for r in train if r["series"] == "alpha"]
        val = _series(terms, "seed-", "/val/mje_cm", True)
        val_img = _series(terms, "seed-", "/val/img", True)
        shares = _series(terms, f"{seeds[0]}/grad_share/", "", False)
        parts = [charts.loss_chart(losses, schedule, f"{seeds[0]}: training loss terms")]
        parts += [charts.line_chart(val, "step", "value", "series", "validation MJE, every seed",
                                    axes=("step", "MJE (cm)"), legend="seed")] if val else []
        parts += [charts.line_chart(val_img, "step", "value", "series", "validation L_img, every seed",
                                    axes=("step", "L_img"), legend="seed")] if val_img else []
        parts += [charts.line_chart(shares, "step", "value", "series", f"{seeds[0]}: gradient-norm share",
                                    axes=("step", "share of the summed norms"), legend="term",
                                    palette=charts.TERM_COLOURS)] if shares else []
        out.append(f"<h3>{text(variant)}</h3><figure>{''.join(parts)}</figure>")
    return "".join(out) or "<p>No training curves were logged.</p>"


def _rate(simulate: dict, key: str, rule: str) -> str | None:
    """A rate with its Wilson interval and trial count, as the table shows it."""
    entry = simulate.get(key)
    if entry is None:
        return None
    return (f"{100 * entry[f'{rule}_rate']:.0f} [{100 * entry[f'{rule}_low']:.0f}, "
            f"{100 * entry[f'{rule}_high']:.0f}] n={entry['trials']}")


def _spread(result: dict, name: str) -> str | None:
    """mean +- sd over seeds of one error, as the table shows it (no sd where the seeds agree: a baseline)."""
    if f"{name}_mean" not in result:
        return None
    sd = result[f"{name}_sd"]
    return f"{result[f'{name}_mean']:.2f}" + (f" ± {sd:.2f}" if np.isfinite(sd) and sd > 0 else "")


def results_rows(metrics: dict[str, dict], simulate: dict, baselines_from: str) -> list[list[object]]:
    """Table I of this run: per variant and baseline (and ground truth), grasp accuracy under both rules and both
    hands on the test split with Wilson intervals (pooled over seeds), MJE, RRE and translation error (mean and
    sd over seeds), zero-shot accuracy and inference (ms), then both rules with each robot hand tried."""
    robots = other_hands(simulate)
    entries = [(f"{v} (model)", v, "model") for v in metrics]
    entries += [(f"{m} grasp (baseline)", baselines_from, m) for m in ("mean", "retrieval")
                if baselines_from in metrics]
    rows = []
    for label, variant, method in entries:
        m = metrics[variant]
        result = m["results"].get(f"{method}/test", {})
        rates = [_rate(simulate, f"{variant}/{method}/{hand}/test", rule) for hand in (*HANDS, *robots)
                 for rule in ("contact", "hold")]
        times = [v for k, v in m.get("inference_s_per_image_median", {}).items() if k.startswith("test/")]
        rows.append([label, *rates[:4], *(_spread(result, e) for e in ("mje_cm", "rre_deg", "transl_cm")),
                     _rate(simulate, f"{variant}/{method}/{SOFTHAND.name}/zeroshot", "contact"),
                     1000.0 * float(np.median(times)) if times and method == "model" else None, *rates[4:]])
    gt = [_rate(simulate, f"ground_truth/ground_truth/{hand}/test", rule) for hand in (*HANDS, *robots)
          for rule in ("contact", "hold")]
    rows.append(["ground truth (ceiling)", *gt[:4], 0.0, 0.0, 0.0,
                 _rate(simulate, f"ground_truth/ground_truth/{SOFTHAND.name}/zeroshot", "contact"), None, *gt[4:]])
    return rows


CURVE_METHODS = {"model": "{group}", "mean": "mean grasp", "retrieval": "retrieval"}


def curve_rows(curves: dict[str, list[dict]], metric: str) -> list[dict]:
    """Chart rows of every curve's model and, once (from the first curve), the two baselines' points."""
    rows = []
    for k, (group, points) in enumerate(sorted(curves.items())):
        for method, label in CURVE_METHODS.items():
            if method != "model" and k:
                continue
            rows += [{"objects": p["train_objects"], "series": label.format(group=group),
                      **{f: p[method][metric][f] for f in ("estimate", "low", "high")}} for p in points]
    return rows


def learning_curve_section(table1: dict) -> str:
    """Test MJE and RRE against the number of training objects, per group of variants, with the baselines, and
    the table of points; a note when no variant was trained on fewer objects."""
    curves = (table1 or {}).get("learning_curves", {})
    if not curves:
        return ("<p>No learning curve: every variant trains on all training objects (the study's configuration "
                "adds variants on nested subsets; docs/design/study.md).</p>")
    charts_ = [charts.curve_chart(curve_rows(curves, m), "objects", "estimate", "low", "high", "series",
                                  f"test {label} against training objects (95% intervals)",
                                  ("training objects (log scale)", f"test {label}"))
               for m, label in (("mje_cm", "MJE (cm)"), ("rre_deg", "RRE (deg)"))]
    rows = [[group, p["train_objects"], p["seeds"], *(_interval(p[method][m]) for method in CURVE_METHODS
                                                       for m in ("mje_cm", "rre_deg"))]
            for group, points in sorted(curves.items()) for p in points]
    head = ["variant", "training objects", "seeds"] + [f"{name} {m}" for name in ("model", "mean", "retrieval")
                                                      for m in ("MJE (cm)", "RRE (deg)")]
    return (f"<figure>{''.join(charts_)}</figure>{table(head, rows)}<p class=\"note\">Each point: the test "
            "split's mean error (every grasp averaged over seeds) with a 95% interval from resampling test objects; "
            "smaller training sets are nested in larger ones (first objects by stable hash). The baselines are "
            "drawn once, from the first variant's subsets; lines that coincide hide one another.</p>")


def _interval(entry: dict) -> str:
    return f"{entry['estimate']:.2f} [{entry['low']:.2f}, {entry['high']:.2f}]"


def comparisons_section(table1: dict) -> str:
    """Every comparison's sentence (its interval and whether it resolves the sign), and the McNemar tests."""
    if not table1:
        return "<p>No comparison table (run the compare stage).</p>"
    lines = "".join(f"<li>{text(line)}</li>" for line in table1.get("sentences", []))
    rows = [[name, hand, rule, t["pairs"], t["only_first"], t["only_second"], t["p_value"]]
            for name, hands in sorted(table1.get("mcnemar", {}).items()) for hand, rules in sorted(hands.items())
            for rule, t in sorted(rules.items())]
    tests = table(["comparison", "hand", "rule", "paired trials", "only the first succeeds", "only the second",
                   "exact McNemar p"], rows, digits=3)
    return (f"<h3>Comparisons (test split, 95% intervals)</h3><ul>{lines}</ul>"
            f"<h3>Paired simulated trials</h3>{tests}<p class=\"note\">A difference is called resolved only "
            "when its interval excludes zero; with few test objects most are not.</p>")


def family_section(metrics: dict[str, dict], variant: str) -> str:
    """MJE and the ambiguity-aware errors per shape family, for the model and the baselines of variant."""
    rows = [[key.replace("/", " / "), r["grasps"], r["mje_cm"], r["root_mje_cm"], r["pa_mje_cm"],
             r["nearest_mje_cm"], r["nearest_rre_deg"]]
            for key, r in sorted(metrics.get(variant, {}).get("per_family", {}).items())]
    if not rows:
        return ""
    return ("<h3>Per shape family</h3>" + table(["method / split / family", "grasp rows", "MJE (cm)",
                                                 "root-aligned MJE", "Procrustes MJE", "MJE to the nearest grasp",
                                                 "RRE to the nearest grasp (deg)"], rows)
            + "<p class=\"note\">Pooled over seeds. Root-aligned: both wrists at the origin; Procrustes: after the "
              "best similarity; nearest: against the closest ground-truth grasp of the same object.</p>")


TABLE_I_HEADER = ["method", "grasp accuracy: contact rule % *", "MJE (cm) *", "RRE (deg) *", "translation (cm) *",
                  "zero-shot grasp accuracy % *", "time (ms/image) *", f"{SOFTHAND.label}: hold rule %",
                  f"{MANO_CAPSULE.label}: contact rule %", f"{MANO_CAPSULE.label}: hold rule %"]


def table_one_header(robots: list[str]) -> list[str]:
    """TABLE_I_HEADER, then both rules' columns of each other hand tried."""
    return TABLE_I_HEADER + [f"{TRIAL_HANDS[hand].label}: {rule} rule %" for hand in robots
                             for rule in ("contact", "hold")]


def table_one_rows(ours: list[list[object]]) -> list[list[object]]:
    """The paper's published rows, then this run's (results_rows), in table_one_header's columns: the columns
    both have first (starred), this run's other hands and rules after."""
    extra = len(ours[0]) - 10 if ours else 0
    paper = [[f"paper: {name}", acc, mje, rre, tr, ycb, 1000.0 * t, None, None, None, *[None] * extra]
             for name, acc, mje, rre, tr, ycb, t in PAPER_TABLE_I]
    run = [[f"this run: {r[0]}", r[1], r[5], r[6], r[7], r[8], r[9], r[2], r[3], r[4], *r[10:]] for r in ours]
    return paper + run


def results_section(metrics: dict[str, dict], simulate: dict, baselines_from: str, table1: dict | None = None) -> str:
    """This run's Table I beside the paper's published rows, the comparable columns aligned and marked, with its
    intervals and comparisons."""
    shown = {v: m for v, m in metrics.items() if not table1 or v in table1.get("variants", metrics)}
    rows = table_one_rows(results_rows(shown, simulate, baselines_from))
    return ("<h3>Table I: the paper's published rows and this run's (test split)</h3>"
            + table(table_one_header(other_hands(simulate)), rows, digits=2)
            + "<p class=\"note\">Starred columns are measured the same way in kind, not on the same data: the paper "
              "used 5,849 GraspXL objects, 512-pixel images, DINOv2, IsaacGym and the QB SoftHand; this run uses "
              "the embedded default (or the study), MuJoCo and a SoftHand-like hand, so no paper number can be "
              "compared with one of this run's. This run's rates are % [Wilson 95% interval] n=trials pooled over "
              "seeds, under the paper's rule (at least two fingers touch) and the stricter hold rule (six pulls, "
              "under 2 cm and 15 degrees); its errors are mean &plusmn; sd over seeds; its zero-shot set is the "
              "held-out shape family (or YCB), the paper's is YCB; its time is the median per image on this run's "
              "device.</p>"
            + comparisons_section(table1 or {}) + family_section(metrics, baselines_from))


def simulation_section(trials: list[dict], snapshots: list[tuple[np.ndarray, str]]) -> str:
    """Trial outcomes by failure type per method and hand (test split), and a few rendered trials."""
    counts = Counter((f"{t['variant']}/{t['method']}", t["hand"], t["failure"] or "success")
                     for t in trials if t["split"] == "test")
    out = []
    for hand in (*HANDS, *OTHER_HANDS):
        rows = [{"method": m, "trials": n, "outcome": o} for (m, h, o), n in sorted(counts.items()) if h == hand]
        if rows:
            out.append(f"<figure>{charts.stacked_bars(rows, 'method', 'trials', 'outcome', hand)}</figure>")
    outcomes = sorted({o for _, _, o in counts})
    methods = sorted({(m, h) for m, h, _ in counts})
    listed = [[f"{m} ({h})", *[counts.get((m, h, o), 0) for o in outcomes]] for m, h in methods]
    out.append(table(["method (hand)", *outcomes], listed))
    out += [image(img, caption) for img, caption in snapshots]
    return "".join(out)


def _study_rate(simulation: dict, key: str, rule: str) -> str | None:
    entry = simulation.get(key, {}).get(rule)
    if entry is None:
        return None
    return f"{100 * entry['estimate']:.0f} [{100 * entry['low']:.0f}, {100 * entry['high']:.0f}] n={entry['n']}"


def study_section(study: dict) -> str:
    """The study's committed Table I (errors over seeds, simulated rates), its comparisons and its learning curve,
    beside this run's; a note when none is published."""
    if not study:
        return ("<p>No study results are published here (`bash setup.sh study` runs the study and publishes its "
                "Table I to <code>study/published/table1.json</code>; docs/design/study.md).</p>")
    reference, sim = study.get("reference", ""), study.get("simulation", {})
    rows = []
    for variant, errors in sorted(study.get("variants", {}).items()):
        spread = [f"{errors[m]['mean']:.2f} ± {errors[m]['sd']:.2f}" for m in ("mje_cm", "rre_deg", "transl_cm")]
        rates = [_study_rate(sim, f"{variant}/model/{hand}", rule) for hand in HANDS for rule in ("contact", "hold")]
        rows.append([f"{variant} (model)", *spread, *rates])
    for method in ("mean", "retrieval"):
        rows.append([f"{method} grasp (baseline)", None, None, None,
                     *(_study_rate(sim, f"{reference}/{method}/{hand}", rule) for hand in HANDS
                       for rule in ("contact", "hold"))])
    head = ["method", "MJE (cm)", "RRE (deg)", "translation (cm)"] + [
        f"{TRIAL_HANDS[hand].label}: {rule} rule %" for hand in HANDS for rule in ("contact", "hold")]
    return (f"<p class=\"note\">The study's results as committed (<code>study/published/table1.json</code>): "
            f"a larger configuration of the same pipeline (docs/design/study.md), not this run.</p>"
            f"{table(head, rows)}" + comparisons_section(study) + "<h3>The study's learning curve</h3>"
            + learning_curve_section(study))
