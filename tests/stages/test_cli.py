"""Every stage's command line types its params: numbers written as YAML reads strings ('1e-3', '1e2') arrive as
numbers, and a value of the wrong type fails before any work with one line naming the key."""

import dataclasses
import typing

import pytest

from pipeline.core import config
from pipeline.core.cli import stage_params
from tests.conftest import ROOT
from tests.stages.test_ingest_stage import run_stage

STAGES = sorted(p.stem for p in (ROOT / "stages").glob("*.py") if p.stem not in ("__init__", "shards"))
NUMBERS_FROM = {"evaluate": "train"}  # a stage whose own section holds no numbers: the shared section it reads


def _numeric_overrides(section: str) -> dict[str, tuple[str, type]]:
    """An override in YAML's string form ('1e-3', '1e1') and the type of every int and float key of section."""
    hints = typing.get_type_hints(config.SECTIONS[section])
    forms = {float: "1e-3", int: "1e1"}
    return {f.name: ("0e0" if f.name == "shard" else forms[hints[f.name]], hints[f.name])
            for f in dataclasses.fields(config.SECTIONS[section]) if hints[f.name] in forms}


@pytest.mark.parametrize("stage", STAGES)
def test_numbers_in_string_form_arrive_as_numbers(stage):
    section = NUMBERS_FROM.get(stage, stage)
    overrides = _numeric_overrides(section)
    typed = stage_params(stage, "", [f"{section}.{k}={raw}" for k, (raw, _) in overrides.items()],
                         shared=(section,) if section != stage else ())[section]
    for key, (raw, kind) in overrides.items():
        value = getattr(typed, key)
        assert type(value) is kind and value == float(raw), (key, value)


@pytest.mark.parametrize("stage", STAGES)
def test_a_value_of_the_wrong_type_fails_before_any_work(stage):
    section = NUMBERS_FROM.get(stage, stage)
    key, (_, kind) = next(iter(_numeric_overrides(section).items()))
    res = run_stage(stage, f"{section}.{key}=abc")
    expected = f"error: {section}.{key} must be {'an integer' if kind is int else 'a number'}, not 'abc'"
    assert res.returncode == 2 and res.stderr.strip().splitlines() == [expected]
