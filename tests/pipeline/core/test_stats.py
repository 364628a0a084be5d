import json
import math

import numpy as np

from pipeline.core.stats import cluster_bootstrap, mcnemar_exact, t_interval, wilson


def test_t_interval_matches_students_t():
    i = t_interval([1.0, 2.0, 3.0])  # mean 2, sd 1, t(0.975, 2) = 4.3027
    assert i.estimate == 2.0 and abs(i.high - (2 + 4.302653 / math.sqrt(3))) < 1e-5 and not i.resolved
    assert t_interval([1.0, 1.1, 0.9]).resolved and math.isnan(t_interval([1.0]).low)


def test_wilson_matches_the_textbook_values():
    i = wilson(8, 10)
    assert abs(i.low - 0.4902) < 1e-4 and abs(i.high - 0.9433) < 1e-4 and i.n == 10
    assert wilson(0, 5).low == 0.0 and math.isnan(wilson(0, 0).estimate)
    json.dumps(i.as_dict())  # numpy scalars inside come out as plain values


def test_exact_mcnemar_counts_only_discordant_pairs():
    first, second = [True] * 5 + [True, False] * 3, [False] * 5 + [True, False] * 3
    t = mcnemar_exact(first, second)
    assert (t["only_first"], t["only_second"], t["pairs"]) == (5, 0, 11) and abs(t["p_value"] - 0.0625) < 1e-12
    assert mcnemar_exact([True, False], [True, False])["p_value"] == 1.0


def test_the_bootstrap_resamples_objects_not_grasps():
    rng = np.random.default_rng(0)
    values = np.concatenate([rng.normal(loc, 0.01, 10) for loc in (-1.0, -0.5, 1.0, 1.5)])  # four objects
    clusters = [f"o{k}" for k in range(4) for _ in range(10)]
    i = cluster_bootstrap(list(values), clusters, resamples=500)
    assert i.n == 4 and i.low < 0 < i.high  # four objects disagree: unresolved, though 40 grasps look tight
    assert cluster_bootstrap(list(values - 3), clusters, resamples=500).resolved
