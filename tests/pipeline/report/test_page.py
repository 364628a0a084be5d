import json
import re

import numpy as np

from pipeline.report import charts, page, sections
from tests.conftest import ROOT


def external_loads(html: str) -> list[str]:
    """src/href attributes and CSS url()s that point outside the page (anything but data: URIs and #anchors)."""
    refs = re.findall(r'(?:src|href)\s*=\s*"([^"]*)"', html) + re.findall(r"url\(([^)]*)\)", html)
    return [r for r in refs if not r.startswith(("data:", "#"))]


def test_a_page_embeds_its_images_escapes_text_and_links_only_its_own_sections():
    img = page.image(np.zeros((4, 4, 3), np.float32), "a <b> & c")
    html = page.document("t", [("one", "One", img + page.table(["x", "y"], [["<i>", float("nan")], ["z", 1.25]]))])
    assert 'src="data:image/png;base64,' in html and "a &lt;b&gt; &amp; c" in html
    assert "&lt;i&gt;" in html and "&ndash;" in html and "1.25" in html
    assert '<section id="one">' in html and '<a href="#one">' in html and external_loads(html) == []


def test_charts_are_inline_svg_and_the_dvc_template_carries_vega_itself():
    svg = charts.line_chart([{"step": s, "value": 1.0 / (s + 1), "term": "mano"} for s in range(5)], "step", "value",
                            "term", "full", log_y=True)
    assert svg.startswith("<svg") and "mano" in svg and external_loads(svg) == []
    template = charts.dvc_plots_template()
    assert "{plot_divs}" in template and "window.vegaEmbed" in template
    markup = re.sub(r"<script[^>]*>.*?</script>", "", template, flags=re.S)  # the bundle's own code aside
    assert "<script src" not in template and external_loads(markup) == []
    assert (ROOT / ".dvc/plots_template.html").read_text() == template  # the committed copy is current


def test_results_rows_put_each_variant_and_baseline_beside_the_ground_truth():
    spread = lambda m, r, t: {"mje_cm_mean": m, "mje_cm_sd": 0.5, "rre_deg_mean": r, "rre_deg_sd": float("nan"),  # noqa
                              "transl_cm_mean": t, "transl_cm_sd": 0.25}
    metrics = {"full": {"results": {"model/test": spread(4.0, 40.0, 5.0), "mean/test": spread(5.0, 50.0, 6.0)},
                        "inference_s_per_image_median": {"test/seed-0": 0.01, "test/seed-1": 0.03}}}
    rate = {"contact_rate": 0.5, "contact_low": 0.15, "contact_high": 0.85, "hold_rate": 0.25, "hold_low": 0.05,
            "hold_high": 0.7, "trials": 4}
    simulate = {f"{m}/{h}/test": rate for m in ("full/model", "full/mean", "ground_truth/ground_truth")
                for h in sections.HANDS}
    rows = sections.results_rows(metrics, simulate, "full")
    assert [r[0] for r in rows] == ["full (model)", "mean grasp (baseline)", "retrieval grasp (baseline)",
                                    "ground truth (ceiling)"]
    assert rows[0][1:3] == ["50 [15, 85] n=4", "25 [5, 70] n=4"]
    assert rows[0][5:8] == ["4.00 ± 0.50", "40.00", "5.00 ± 0.25"] and rows[0][9] == 20.0
    assert rows[2][1] is None and rows[2][5] is None  # no retrieval results given


def test_the_comparisons_say_which_differences_are_resolved():
    table1 = {"sentences": ["full minus mean (object bootstrap), mje_cm: -0.50 cm [-0.90, -0.10], n=5: resolved: "
                            "lower"], "mcnemar": {"full_vs_mean": {"softhand": {"hold": {
                                "pairs": 10, "only_first": 4, "only_second": 0, "p_value": 0.125}}}}}
    html = sections.comparisons_section(table1)
    assert "resolved: lower" in html and "0.125" in html and "paired trials" in html
    assert "run the compare stage" in sections.comparisons_section({})


def test_the_gallery_caps_its_objects_keeping_test_and_zero_shot_ones_first():
    from pipeline.steps.report import gallery_objects

    objects = [{"object_id": f"o{k}", "split": s} for k, s in enumerate(["train", "test", "train", "zeroshot"])]
    assert [o["object_id"] for o in gallery_objects(objects, 3)] == ["o0", "o1", "o3"]
    assert len(gallery_objects(objects, 24)) == 4


def _point(objects: int, model: float) -> dict:
    entry = lambda v: {"estimate": v, "low": v - 0.5, "high": v + 0.5, "n": 4, "resolved": True}  # noqa: E731
    return {"train_objects": objects, "seeds": 5, **{method: {"mje_cm": entry(v), "rre_deg": entry(10 * v)}
                                                     for method, v in (("model", model), ("mean", 5.0),
                                                                       ("retrieval", 4.5))}}


def test_the_learning_curve_plots_each_group_once_with_the_baselines_once():
    curves = {"full": [_point(6, 4.8), _point(24, 4.0)], "no_photometric": [_point(6, 4.9), _point(24, 4.2)]}
    rows = sections.curve_rows(curves, "mje_cm")
    assert sorted({r["series"] for r in rows}) == ["full", "mean grasp", "no_photometric", "retrieval"]
    assert len(rows) == 8 and {r["objects"] for r in rows} == {6, 24}
    html = sections.learning_curve_section({"learning_curves": curves})
    assert html.count("<svg") == 2 and "4.00 [3.50, 4.50]" in html and "training objects" in html
    assert "No learning curve" in sections.learning_curve_section({"learning_curves": {}})


def test_table_one_shows_only_the_variants_trained_on_every_object():
    metrics = {v: {"results": {}, "per_family": {}} for v in ("full", "full_n6")}
    html = sections.results_section(metrics, {}, "full", {"variants": {"full": {}}, "sentences": []})
    assert "full (model)" in html and "full_n6" not in html


def test_the_study_section_shows_the_published_table_one_comparisons_and_curve():
    from tests.conftest import ROOT

    study = json.loads((ROOT / "study" / "published" / "table1.json").read_text())
    html = sections.study_section(study)
    full = study["variants"]["full"]["mje_cm"]
    assert f"{full['mean']:.2f} ± {full['sd']:.2f}" in html and "retrieval grasp (baseline)" in html
    assert html.count("<svg") == 2 and "Paired simulated trials" in html
    assert "No study results are published" in sections.study_section({})


def test_table_one_puts_the_paper_s_rows_beside_this_run_s_in_the_shared_columns():
    ours = [["full (model)", "50 [15, 85] n=4", "25 [5, 70] n=4", "60 [30, 85] n=4", "20 [5, 50] n=4",
             "4.00 ± 0.50", "40.00", "5.00 ± 0.25", "40 [10, 80] n=5", 20.0]]
    rows = sections.table_one_rows(ours)
    assert len(rows[0]) == len(rows[-1]) == len(sections.TABLE_I_HEADER)
    assert rows[2] == ["paper: GraspLAT (ours)", 61.4, 1.58, 15.15, 5.23, 63.2, 380.0, None, None, None]
    assert rows[-1] == ["this run: full (model)", "50 [15, 85] n=4", "4.00 ± 0.50", "40.00", "5.00 ± 0.25",
                        "40 [10, 80] n=5", 20.0, "25 [5, 70] n=4", "60 [30, 85] n=4", "20 [5, 50] n=4"]


def test_table_one_gains_both_rules_of_each_other_hand_the_run_tried():
    metrics = {"full": {"results": {}, "inference_s_per_image_median": {}}}
    rate = {"contact_rate": 0.5, "contact_low": 0.15, "contact_high": 0.85, "hold_rate": 0.25, "hold_low": 0.05,
            "hold_high": 0.7, "trials": 4}
    simulate = {f"{m}/{h}/test": rate for m in ("full/model", "ground_truth/ground_truth")
                for h in (*sections.HANDS, "shadow")}
    assert sections.other_hands(simulate) == ["shadow"] and sections.other_hands({}) == []
    html = sections.results_section(metrics, simulate, "full")
    header = sections.table_one_header(["shadow"])
    assert header[-2:] == ["Shadow Hand: contact rule %", "Shadow Hand: hold rule %"]
    assert all(f"<th>{h}</th>" in html for h in header[-2:]) and "Allegro" not in html
    rows = sections.table_one_rows(sections.results_rows(metrics, simulate, "full"))
    assert {len(r) for r in rows} == {len(header)}
    assert rows[-1][-2:] == ["50 [15, 85] n=4", "25 [5, 70] n=4"] and rows[0][-2:] == [None, None]
