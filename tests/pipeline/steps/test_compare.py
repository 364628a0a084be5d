from pipeline.steps.compare import (
    METRICS,
    learning_curves,
    mcnemar,
    model_minus_baseline,
    paired_difference,
    table1,
    table_rows,
)


def _rows(variant: str, offset: float, seeds=(0, 1, 2), objects=("a", "b", "c", "d")) -> list[dict]:
    rows = []
    for seed in seeds:
        for k, obj in enumerate(objects):
            for g in range(3):
                for method, extra in (("model", offset + 0.01 * seed), ("mean", 1.0), ("retrieval", 0.1 * k - 0.15)):
                    rows.append({"variant": variant, "method": method, "seed": seed, "split": "test",
                                 "grasp_id": f"{obj}/{g}", "object_id": obj,
                                 **{m: 4.0 + extra + 0.1 * g for m in METRICS}})
    return rows


def _trials(variant: str, method: str, success: bool, seeds=(0, 1, 2)) -> list[dict]:
    return [{"variant": variant, "method": method, "seed": s, "hand": "softhand", "split": "test",
             "grasp_id": f"g{k}", "contact_success": success, "hold_success": success and k % 2 == 0}
            for s in seeds for k in range(4)]


def test_a_consistent_paired_difference_is_resolved_and_a_tie_is_not():
    full, worse = _rows("full", 0.0), _rows("other", 0.5)
    assert paired_difference(worse, full)["mje_cm"].resolved and paired_difference(worse, full)["mje_cm"].low > 0
    assert not paired_difference(full, full)["mje_cm"].resolved


def test_the_model_against_the_baselines_by_object_bootstrap():
    full = _rows("full", 0.0)
    assert model_minus_baseline(full, "mean")["mje_cm"].high < 0  # one metre better everywhere
    assert not model_minus_baseline(full, "retrieval")["mje_cm"].resolved  # better on two objects, worse on two


def test_mcnemar_pairs_the_same_grasps_and_seeds_and_the_table_reads_as_sentences():
    trials = _trials("full", "model", True) + _trials("full", "mean", False, seeds=(0,))
    test = mcnemar(trials, ("full", "model"), ("full", "mean"))["softhand"]["contact"]
    assert test["pairs"] == 12 and test["only_first"] == 12 and test["p_value"] < 0.001
    table = table1({"full": _rows("full", 0.0), "other": _rows("other", 0.5)}, trials, "full", "full", resamples=200)
    assert set(table["vs_reference"]) == {"other"} and table["vs_baselines"]["mean"]["mje_cm"]["resolved"]
    assert any(s.startswith("other minus full (paired over seeds), mje_cm: +0.50 cm") and "resolved: higher" in s
               for s in table["sentences"])
    assert table["simulation"]["full/model/softhand"]["contact"]["estimate"] == 1.0


def test_the_ground_truth_is_tested_against_the_mean_and_unsimulated_variants_are_left_out():
    trials = (_trials("full", "model", True) + _trials("full", "mean", False, seeds=(0,))
              + _trials("ground_truth", "ground_truth", True, seeds=(-1,)))
    table = table1({"full": _rows("full", 0.0), "other": _rows("other", 0.5)}, trials, "full", "full", resamples=200)
    assert set(table["mcnemar"]) == {"full_vs_mean", "ground_truth_vs_mean"}
    gt = table["mcnemar"]["ground_truth_vs_mean"]["softhand"]["contact"]
    assert gt["pairs"] == 4 and gt["only_first"] == 4


def test_learning_curves_group_variants_that_differ_only_in_training_objects():
    predictions = {"full": _rows("full", 0.0), "full_n2": _rows("full_n2", 0.8), "full_n1": _rows("full_n1", 1.5),
                   "other": _rows("other", 0.2)}
    configs = {"full": ("photometric",), "full_n2": ("photometric",), "full_n1": ("photometric",),
               "other": ("none",)}
    counts = {"full": 4, "full_n2": 2, "full_n1": 1, "other": 4}
    curves = learning_curves(predictions, configs, counts, resamples=200)
    assert list(curves) == ["full"]  # "other" has one size only
    points = curves["full"]
    assert [p["train_objects"] for p in points] == [1, 2, 4] and points[0]["seeds"] == 3
    mje = [p["model"]["mje_cm"]["estimate"] for p in points]
    assert mje == sorted(mje, reverse=True) and abs(mje[0] - mje[2] - 1.5) < 1e-6
    assert points[0]["model"]["mje_cm"]["low"] - 1e-9 <= mje[0] <= points[0]["model"]["mje_cm"]["high"] + 1e-9
    assert points[2]["mean"]["rre_deg"]["n"] == 4  # four objects resampled


def test_table_rows_give_every_method_one_flat_row_with_the_same_error_keys():
    trials = (_trials("full", "model", True) + _trials("full", "mean", False, seeds=(0,))
              + _trials("ground_truth", "ground_truth", True, seeds=(-1,)))
    predictions = {"full": _rows("full", 0.0), "other": _rows("other", 0.5)}
    rows = table_rows(table1(predictions, trials, "full", "full", resamples=200), predictions, "full")
    assert list(rows) == ["full", "other", "mean", "retrieval", "ground_truth"]
    assert all(isinstance(v, (int, float)) for row in rows.values() for v in row.values())
    assert abs(rows["other"]["mje_cm"] - rows["full"]["mje_cm"] - 0.5) < 1e-9 and rows["full"]["seeds"] == 3
    assert abs(rows["other"]["minus_full_mje_cm"] - 0.5) < 1e-9 and rows["other"]["minus_full_mje_low"] > 0
    mean = rows["mean"]  # 1 cm worse than seed 0, 0.99 than the model averaged over its seeds
    assert abs(mean["minus_full_mje_cm"] - 0.99) < 1e-9
    assert mean["minus_full_mje_low"] <= mean["minus_full_mje_cm"] <= mean["minus_full_mje_high"]
    assert (rows["full"]["contact_softhand"], mean["contact_softhand"], mean["trials"]) == (1.0, 0.0, 4)
    assert rows["ground_truth"]["mje_cm"] == 0.0 and rows["ground_truth"]["hold_softhand"] == 0.5
    assert "contact_softhand" not in rows["other"]  # not simulated
