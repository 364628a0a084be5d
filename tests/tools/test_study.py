from pathlib import Path

import pytest
import yaml

from pipeline.core.params import load_settings
from tools.study import StudyConfigError, stale, study_dvcfile, study_params

ROOT = Path(__file__).resolve().parents[2]


def test_the_generated_study_files_are_up_to_date():
    assert stale(ROOT) == [], "run python -m tools.study"


def test_study_stages_are_the_defaults_run_from_study_against_the_repository_code():
    pipeline = yaml.safe_load((ROOT / "dvc.yaml").read_text())
    study = study_dvcfile(pipeline)
    assert study["stages"].keys() == pipeline["stages"].keys()
    render = study["stages"]["render"]
    assert render["foreach"] == pipeline["stages"]["render"]["foreach"]
    assert render["do"]["cmd"].startswith("PYTHONPATH=.. python -m stages.render ")
    assert "../pipeline/render" in render["do"]["deps"] and "${ingest.out_dir}" in render["do"]["deps"]
    assert all(not d.startswith(("pipeline/", "stages/")) for s in study["stages"].values()
               for d in s.get("do", s)["deps"])


def test_the_study_fingerprints_its_own_inputs_from_study_against_the_repository_code():
    inputs = study_dvcfile(yaml.safe_load((ROOT / "inputs" / "dvc.yaml").read_text()))
    stage = inputs["stages"]["inputs"]
    assert stage["wdir"] == ".." and stage["cmd"] == "PYTHONPATH=.. python -m stages.inputs"
    assert inputs["vars"] == ["../params.yaml:inputs"] and "../pipeline/core/cli.py" in stage["deps"]


def test_overrides_must_name_existing_parameters_and_replace_variants_whole():
    params = {"train": {"epochs": 20, "seeds": [0]}, "variants": {"full": {"stride": 7}}}
    merged = study_params(params, {"train": {"epochs": 10}, "variants": {"a": {"stride": 14}}})
    assert merged == {"train": {"epochs": 10, "seeds": [0]}, "variants": {"a": {"stride": 14}}}
    with pytest.raises(StudyConfigError, match="'train.epoch'"):
        study_params(params, {"train": {"epoch": 10}})


def test_the_study_params_are_valid_and_at_study_scale():
    path = ROOT / "study" / "params.yaml"
    s = load_settings(("synthesize", "train", "variants", "fit_objects"), [], path)
    assert s["synthesize"].num_objects >= 96 and len(s["train"].seeds) >= 5
    sizes = sorted({v.train_objects for v in s["variants"].values()})
    assert len(sizes) >= 4  # 0: every training object
