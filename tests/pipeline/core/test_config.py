"""params.yaml is the one source of the pipeline's defaults: every section has a type, and no library dataclass
that a stage fills from a section by name has a default that contradicts it."""

import dataclasses
import typing

import pytest
import yaml

from pipeline.core import config
from pipeline.core.executor import Compute
from pipeline.core.params import load_settings
from pipeline.grasp.optimize import GraspSettings
from pipeline.grasp.synthesize import SynthSettings
from pipeline.handsplat.fit import HandFitSettings
from pipeline.ingest.inputs import InputLimits
from pipeline.model.train import TrainSettings
from pipeline.objects.families import DEFAULT_FAMILIES
from pipeline.render.views import RenderSettings
from pipeline.sim.collision import DecompositionSettings
from pipeline.sim.runner import HANDS
from pipeline.sim.scene import Physics
from pipeline.sim.trial import Protocol
from pipeline.splat.objects import ObjectFitSettings
from pipeline.splat.render import BACKENDS
from tests.conftest import ROOT

PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())
FILLED_BY_NAME = {  # section -> the library settings its stage fills with pipeline.core.settings.pick
    "compute": [Compute], "synthesize": [SynthSettings, GraspSettings], "ingest": [InputLimits],
    "render": [RenderSettings],
    "fit_objects": [ObjectFitSettings], "fit_hand": [HandFitSettings], "collision": [DecompositionSettings],
    "train": [TrainSettings], "simulate": [Physics, Protocol],
}


def test_every_section_has_a_type_and_params_yaml_loads_into_all_of_them():
    assert set(PARAMS) == set(config.SECTIONS)
    typed = load_settings(tuple(config.SECTIONS), [], ROOT / "params.yaml")
    assert typed["shards"].count == len(PARAMS["shards"]["ids"])
    assert set(typed["variants"]) == set(PARAMS["variants"]) and typed["train"].variant in typed["variants"]


@pytest.mark.parametrize("section", sorted(FILLED_BY_NAME))
def test_no_library_default_contradicts_params_yaml(section):
    values = PARAMS[section]
    for cls in FILLED_BY_NAME[section]:
        shared = [f for f in dataclasses.fields(cls) if f.name in values]
        assert shared, f"{cls.__name__} takes nothing from {section}"
        for f in shared:
            if f.default is not dataclasses.MISSING:
                assert f.default == values[f.name], f"{cls.__name__}.{f.name} = {f.default!r}, params.yaml " \
                                                    f"{section}.{f.name} = {values[f.name]!r}"


def test_the_choices_of_the_types_are_the_code_s():
    assert set(typing.get_args(config.Backend)) <= set(BACKENDS)
    hands = typing.get_type_hints(config.Simulate)["hands"]
    assert typing.get_args(typing.get_args(hands)[0]) == HANDS


def test_the_catalog_s_default_families_are_params_yaml_s():
    assert list(DEFAULT_FAMILIES) == PARAMS["synthesize"]["families"]


def test_a_negative_train_objects_is_refused_before_any_work():
    with pytest.raises(ValueError, match="variants.full.train_objects must be at least 0, not -2"):
        load_settings(("variants",), ["variants.full.train_objects=-2"], ROOT / "params.yaml")
