"""Intervals and tests for comparing runs: a t interval over seeds, an object-cluster bootstrap (grasps of one
object are not independent), Wilson intervals for rates and the exact McNemar test for paired trials. Every
interval is two-sided at 95% unless asked otherwise."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class Interval:
    """An estimate with its confidence interval and the sample it came from."""

    estimate: float
    low: float
    high: float
    n: int

    @property
    def resolved(self) -> bool:
        """Whether the interval excludes zero (so the sign of the estimate is resolved)."""
        return self.low > 0 or self.high < 0

    def as_dict(self) -> dict:
        """Plain Python values (JSON-ready, whatever numpy types built the interval)."""
        return {"estimate": float(self.estimate), "low": float(self.low), "high": float(self.high), "n": int(self.n),
                "resolved": bool(self.resolved)}


def t_interval(values: list[float], confidence: float = 0.95) -> Interval:
    """Mean of values (e.g. per-seed paired differences) with Student's t interval; NaN bounds for n < 2."""
    x = np.asarray(values, np.float64)
    if len(x) < 2:
        mean = float(x.mean()) if len(x) else math.nan
        return Interval(mean, math.nan, math.nan, len(x))
    half = stats.t.ppf(0.5 + confidence / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return Interval(float(x.mean()), float(x.mean() - half), float(x.mean() + half), len(x))


def cluster_bootstrap(values: list[float], clusters: list[str], resamples: int = 2000, seed: int = 0,
                      confidence: float = 0.95) -> Interval:
    """Mean of values (e.g. per-grasp differences) with a percentile interval from resampling whole clusters
    (objects) with replacement; n is the number of clusters (NaN without values)."""
    x = np.asarray(values, np.float64)
    if len(x) == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    names = sorted(set(clusters))
    index = {name: np.flatnonzero(np.asarray(clusters) == name) for name in names}
    sums = np.array([x[index[n]].sum() for n in names])
    counts = np.array([len(index[n]) for n in names])
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(names), size=(resamples, len(names)))
    means = sums[picks].sum(1) / counts[picks].sum(1)
    alpha = (1 - confidence) / 2
    return Interval(float(x.mean()), float(np.quantile(means, alpha)), float(np.quantile(means, 1 - alpha)),
                    len(names))


def wilson(successes: int, trials: int, confidence: float = 0.95) -> Interval:
    """A rate with Wilson's score interval (NaN for no trials)."""
    if trials == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return Interval(p, centre - half, centre + half, trials)


def mcnemar_exact(first: list[bool], second: list[bool]) -> dict:
    """Exact (binomial) two-sided McNemar test of paired outcomes: the discordant pairs and the p-value."""
    a, b = np.asarray(first, bool), np.asarray(second, bool)
    only_first, only_second = int((a & ~b).sum()), int((~a & b).sum())
    discordant = only_first + only_second
    p = 1.0 if discordant == 0 else float(stats.binomtest(only_first, discordant, 0.5).pvalue)
    return {"pairs": len(a), "only_first": only_first, "only_second": only_second, "p_value": p}
