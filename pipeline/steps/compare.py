"""The compare stage's work: Table I of the run with its intervals. Every variant's errors over seeds; each
variant against the full model as the paired per-seed difference (t interval over seeds); the model against each
baseline as the per-grasp difference with an object-cluster bootstrap interval (grasps of one object are not
independent); simulated success rates with Wilson intervals; exact McNemar tests on paired trials; and one
sentence per comparison saying whether its interval resolves the sign."""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from pipeline.core.stats import Interval, cluster_bootstrap, mcnemar_exact, t_interval, wilson

METRICS = ("mje_cm", "rre_deg", "transl_cm", "root_mje_cm", "pa_mje_cm", "nearest_mje_cm", "nearest_rre_deg")
RULES = {"contact": "contact_success", "hold": "hold_success"}
UNITS = {"mje_cm": "cm", "rre_deg": "deg", "transl_cm": "cm", "root_mje_cm": "cm", "pa_mje_cm": "cm",
         "nearest_mje_cm": "cm", "nearest_rre_deg": "deg"}


def _per_seed_means(rows: list[dict], method: str, split: str) -> dict[int, dict[str, float]]:
    """seed -> the mean of every metric over the split's grasps of method."""
    by_seed: dict[int, list[dict]] = defaultdict(list)
    for r in rows:
        if r["method"] == method and r["split"] == split:
            by_seed[r["seed"]].append(r)
    return {seed: {m: float(np.mean([r[m] for r in rs])) for m in METRICS} for seed, rs in sorted(by_seed.items())}


def variant_errors(rows: list[dict], split: str = "test") -> dict:
    """Per metric of the model: the mean and standard deviation over seeds (and how many seeds)."""
    seeds = _per_seed_means(rows, "model", split)
    out = {}
    for m in METRICS:
        values = [v[m] for v in seeds.values()]
        out[m] = {"mean": float(np.mean(values)) if values else float("nan"),
                  "sd": float(np.std(values, ddof=1)) if len(values) > 1 else float("nan"), "seeds": len(values)}
    return out


def paired_difference(rows: list[dict], reference: list[dict], split: str = "test") -> dict[str, Interval]:
    """Per metric: the variant's minus the reference's seed mean, paired by seed, with its t interval."""
    mine, ref = _per_seed_means(rows, "model", split), _per_seed_means(reference, "model", split)
    shared = sorted(set(mine) & set(ref))
    return {m: t_interval([mine[s][m] - ref[s][m] for s in shared]) for m in METRICS}


def _grasp_errors(rows: list[dict], method: str, split: str) -> dict[str, tuple[str, dict[str, float]]]:
    """Per grasp of split, in row order: its object and method's error per metric, averaged over seeds."""
    by_grasp: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        if r["method"] == method and r["split"] == split:
            by_grasp[r["grasp_id"]].append(r)
    return {g: (rs[0]["object_id"], {m: float(np.mean([r[m] for r in rs])) for m in METRICS})
            for g, rs in by_grasp.items()}


def model_minus_baseline(rows: list[dict], baseline: str, split: str = "test", resamples: int = 2000,
                         seed: int = 0) -> dict[str, Interval]:
    """Per metric: the model's error minus the baseline's per grasp (each averaged over seeds), with an
    object-cluster bootstrap interval."""
    mine, theirs = _grasp_errors(rows, "model", split), _grasp_errors(rows, baseline, split)
    paired = [g for g in mine if g in theirs]
    objects = [mine[g][0] for g in paired]
    return {m: cluster_bootstrap([mine[g][1][m] - theirs[g][1][m] for g in paired], objects, resamples, seed)
            for m in METRICS}


def success_rates(trials: list[dict], split: str = "test") -> dict:
    """Per variant/method and hand: each rule's rate pooled over seeds, with its Wilson interval."""
    groups: dict[str, list[dict]] = defaultdict(list)
    for t in trials:
        if t["split"] == split:
            groups[f"{t['variant']}/{t['method']}/{t['hand']}"].append(t)
    return {key: {rule: wilson(sum(t[col] for t in ts), len(ts)).as_dict() for rule, col in RULES.items()}
            for key, ts in sorted(groups.items())}


def _trials_of(trials: list[dict], hand: str, split: str, variant_method: tuple[str, str]) -> dict:
    """(grasp id, seed) -> trial of one hand, split and (variant, method)."""
    return {(t["grasp_id"], t["seed"]): t for t in trials
            if t["hand"] == hand and t["split"] == split and (t["variant"], t["method"]) == variant_method}


def mcnemar(trials: list[dict], first: tuple[str, str], second: tuple[str, str], split: str = "test") -> dict:
    """Per hand and rule: the exact McNemar test of (variant, method) first against second on the same grasps
    (and seeds, where second has them; else its one trial per grasp)."""
    out = {}
    for hand in sorted({t["hand"] for t in trials}):
        a, b = (_trials_of(trials, hand, split, vm) for vm in (first, second))
        b_any = {g: t for (g, _), t in b.items()}
        pairs = [(ta, b.get(key) or b_any.get(key[0])) for key, ta in sorted(a.items())]
        pairs = [(ta, tb) for ta, tb in pairs if tb is not None]
        out[hand] = {rule: mcnemar_exact([ta[col] for ta, _ in pairs], [tb[col] for _, tb in pairs])
                     for rule, col in RULES.items()}
    return out


def sentence(what: str, metric: str, interval: Interval) -> str:
    """One line saying whether the interval of a difference resolves its sign."""
    est, lo, hi = interval.estimate, interval.low, interval.high
    verdict = ("resolved: lower" if hi < 0 else "resolved: higher" if lo > 0 else "not resolved (the interval "
               "includes zero)") if np.isfinite(lo) else "not resolved (too few samples for an interval)"
    return f"{what}, {metric}: {est:+.2f} {UNITS[metric]} [{lo:+.2f}, {hi:+.2f}], n={interval.n}: {verdict}"


def curve_point(rows: list[dict], objects: int, resamples: int = 2000, split: str = "test") -> dict:
    """One learning-curve point: per method (model, mean, retrieval) and metric (MJE, RRE), the mean test error
    with an object-cluster bootstrap interval (grasps averaged over seeds)."""
    out: dict = {"train_objects": objects, "seeds": len({r["seed"] for r in rows})}
    for method in ("model", "mean", "retrieval"):
        errors = _grasp_errors(rows, method, split)
        ids = sorted(errors)
        out[method] = {m: cluster_bootstrap([errors[g][1][m] for g in ids], [errors[g][0] for g in ids],
                                            resamples).as_dict() for m in ("mje_cm", "rre_deg")}
    return out


def learning_curves(predictions: dict[str, list[dict]], configs: dict[str, tuple], train_objects: dict[str, int],
                    resamples: int = 2000) -> dict:
    """Per group of variants that differ only in their training objects (configs: variant -> its settings but
    those), named by the variant trained on all of them: the curve's points by training objects (groups of two
    or more sizes only)."""
    groups: dict[tuple, list[str]] = defaultdict(list)
    for v in predictions:
        groups[configs[v]].append(v)
    out = {}
    for members in groups.values():
        if len({train_objects[v] for v in members}) < 2:
            continue
        name = min(members, key=lambda v: (-train_objects[v], v))
        out[name] = [curve_point(predictions[v], train_objects[v], resamples)
                     for v in sorted(members, key=lambda v: train_objects[v])]
    return out


def table1(predictions: dict[str, list[dict]], trials: list[dict], reference: str, baselines_from: str,
           resamples: int = 2000) -> dict:
    """Table I with its intervals, significance tests and the sentences that read them (test split)."""
    ref = predictions[reference]
    out = {"reference": reference, "variants": {v: variant_errors(rows) for v, rows in predictions.items()},
           "vs_reference": {}, "vs_baselines": {}, "simulation": success_rates(trials), "mcnemar": {},
           "sentences": []}
    for v, rows in predictions.items():
        if v != reference:
            diff = paired_difference(rows, ref)
            out["vs_reference"][v] = {m: i.as_dict() for m, i in diff.items()}
            out["sentences"] += [sentence(f"{v} minus {reference} (paired over seeds)", m, diff[m])
                                 for m in ("mje_cm", "rre_deg", "transl_cm")]
    for baseline in ("mean", "retrieval"):
        diff = model_minus_baseline(predictions[baselines_from], baseline, resamples=resamples)
        out["vs_baselines"][baseline] = {m: i.as_dict() for m, i in diff.items()}
        out["sentences"] += [sentence(f"{baselines_from} minus {baseline} (object bootstrap)", m, diff[m])
                             for m in ("mje_cm", "rre_deg", "transl_cm")]
    pairs = [(f"{v}_vs_{reference}", (reference, "model"), (v, "model")) for v in predictions if v != reference]
    pairs.append((f"{baselines_from}_vs_mean", (baselines_from, "model"), (baselines_from, "mean")))
    pairs.append(("ground_truth_vs_mean", ("ground_truth", "ground_truth"), (baselines_from, "mean")))
    simulated = {(t["variant"], t["method"]) for t in trials}
    for name, first, second in pairs:
        if first in simulated and second in simulated:
            out["mcnemar"][name] = mcnemar(trials, first, second)
    return out


ROW_ERRORS = ("mje_cm", "rre_deg", "transl_cm")


def table_rows(result: dict, predictions: dict[str, list[dict]], baselines_from: str) -> dict[str, dict]:
    """Table I (result: table1's) as one flat row per method, the variants' models, the mean grasp, retrieval and
    the ground truth, with the same keys: test errors (mean and sd over seeds), this minus the reference on MJE
    with its 95% interval, and the simulated success rates per hand. `dvc metrics show` prints a line for each."""
    reference = result["reference"]
    rows = {v: {**{m: e[m]["mean"] for m in ROW_ERRORS}, **{f"{m}_sd": e[m]["sd"] for m in ROW_ERRORS},
                "seeds": e["mje_cm"]["seeds"]} for v, e in result["variants"].items()}
    for baseline in ("mean", "retrieval"):
        seeds = _per_seed_means(predictions[baselines_from], baseline, "test")
        rows[baseline] = {m: float(np.mean([s[m] for s in seeds.values()])) for m in ROW_ERRORS}
    rows["ground_truth"] = dict.fromkeys(ROW_ERRORS, 0.0)
    for v, diff in result["vs_reference"].items():
        rows[v] |= _difference(diff["mje_cm"], reference, 1)
    for baseline, diff in result["vs_baselines"].items():
        rows[baseline] |= _difference(diff["mje_cm"], reference, -1)  # stored as the reference minus the baseline
    for key, rates in result["simulation"].items():
        variant, method, hand = key.split("/")
        name = variant if method == "model" else method
        if name in rows and (method == "model" or variant in (baselines_from, "ground_truth")):
            rows[name] |= {f"{rule}_{hand}": rates[rule]["estimate"] for rule in RULES} | {
                "trials": rates["hold"]["n"]}
    return rows


def _difference(interval: dict, reference: str, sign: int) -> dict[str, float]:
    """This minus reference on MJE (sign -1: interval is reference minus this) with its 95% bounds."""
    low, high = sorted((sign * interval["low"], sign * interval["high"]))
    return {f"minus_{reference}_mje_cm": sign * interval["estimate"], f"minus_{reference}_mje_low": low,
            f"minus_{reference}_mje_high": high}
