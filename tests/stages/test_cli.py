"""Every stage's command line types its params: numbers written as YAML reads strings ('1e-3', '1e2') arrive as
numbers, and a value of the wrong type fails before any work with one line naming the key."""

import dataclasses
import typing

import pytest

from pipeline.core import config
from pipeline.core.cli import stage_params
from pipeline.core.settings import Range, SettingsError
from tests.conftest import ROOT
from tests.stages.test_ingest_stage import run_stage

STAGES = sorted(p.stem for p in (ROOT / "stages").glob("*.py") if p.stem not in ("__init__", "shards"))
NUMBERS_FROM = {"evaluate": "train", "inputs": "ingest"}  # stages whose own section holds no numbers: a shared one


def _in_range(kind: type, annotated) -> str:
    """A value of kind in YAML's string form ('1e-3', '1e1', which YAML reads as strings) inside the field's Range."""
    bounds = next((m for m in typing.get_args(annotated)[1:] if isinstance(m, Range)), Range())
    for raw in ("1e-3", "1e1", "1e0", "0e0", "3e0") if kind is float else ("1e1", "1e0", "0e0", "3e0"):
        try:
            bounds.check(float(raw), "")
            return raw
        except SettingsError:
            continue
    raise AssertionError(f"no test value inside {bounds}")


def _numeric_overrides(section: str) -> dict[str, tuple[str, type]]:
    """An override in YAML's string form inside the field's range, and the type of every int and float key."""
    cls = config.SECTIONS[section]
    hints, annotated = typing.get_type_hints(cls), typing.get_type_hints(cls, include_extras=True)
    return {f.name: (_in_range(hints[f.name], annotated[f.name]), hints[f.name])
            for f in dataclasses.fields(cls) if hints[f.name] in (int, float)}


@pytest.mark.parametrize("override, message", [
    ("render.size=-5", "render.size must be between 8 and 4096, not -5"),
    ("render.size=100000", "render.size must be between 8 and 4096, not 100000"),
    ("render.size=32.7", "render.size must be an integer, not 32.7"),
    ("render.size=[", "override 'render.size=[': the value is not valid YAML (expected the node content, but found "
                      "'<stream end>')"),
    ("render.supersample=0", "render.supersample must be between 1 and 8, not 0"),
    ("render.object_views=0", "render.object_views must be at least 1, not 0"),
    ("render.heldout_every=0", "render.heldout_every must be at least 1, not 0"),
    ("render.fov_deg=180", "render.fov_deg must be above 0 and below 180, not 180.0"),
])
def test_a_value_out_of_range_or_malformed_fails_before_any_work(override, message):
    res = run_stage("render", override)
    assert res.returncode == 2 and res.stderr.strip().splitlines() == [f"error: {message}"]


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
