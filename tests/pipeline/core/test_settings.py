import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import pytest

from pipeline.core.settings import SettingsError, coerce, pick, typed


@dataclass(frozen=True)
class Inner:
    steps: int
    rate: float = 0.5


@dataclass(frozen=True)
class Section:
    size: int
    lr: float
    on: bool
    name: str
    out: Path
    only: list[str]
    mode: Literal["a", "b"]
    inner: dict[str, Inner]


GOOD = {"size": "1e2", "lr": "1e-3", "on": "true", "name": 7, "out": "data/x", "only": ["a"], "mode": "b",
        "inner": {"k": {"steps": 3.0}}}


def test_values_are_coerced_by_the_fields_types():
    s = typed(Section, GOOD, "sec")
    assert s == Section(100, 0.001, True, "7", Path("data/x"), ["a"], "b", {"k": Inner(3)})
    assert type(s.size) is int and type(s.lr) is float and type(s.inner["k"].steps) is int


@pytest.mark.parametrize("key,value,message", [
    ("size", 32.7, "sec.size must be an integer, not 32.7"),
    ("size", "abc", "sec.size must be an integer, not 'abc'"),
    ("size", True, "sec.size must be an integer"),
    ("lr", "nan", "sec.lr must be finite"),
    ("on", "maybe", "sec.on must be true or false"),
    ("only", "mug_003", "sec.only must be a list such as [a, b]"),
    ("mode", "c", "sec.mode must be one of a, b, not 'c'"),
    ("out", 3, "sec.out must be a path"),
    ("inner", {"k": {"steps": 1, "rte": 2}}, "unknown parameter sec.inner.k.rte"),
])
def test_a_bad_value_is_refused_with_its_key(key, value, message):
    with pytest.raises(SettingsError, match=message.replace("[", r"\[").replace("]", r"\]")):
        typed(Section, {**GOOD, key: value}, "sec")


def test_unknown_and_missing_keys_are_refused_with_the_known_ones():
    with pytest.raises(SettingsError, match=r"unknown parameter sec.sise \(known: inner, lr, mode, name, "):
        typed(Section, {**GOOD, "sise": 3}, "sec")
    with pytest.raises(SettingsError, match=r"missing parameter sec.size \(known: "):
        typed(Section, {k: v for k, v in GOOD.items() if k != "size"}, "sec")


def test_pick_fills_a_dataclass_by_name_and_keeps_its_other_defaults():
    s = typed(Section, GOOD, "sec")
    assert pick(Inner, s, steps=4) == Inner(4)
    with pytest.raises(TypeError):
        pick(Inner, s)  # steps has no default and the section has none


def test_an_annotated_range_is_checked_after_coercion():
    from typing import Annotated

    from pipeline.core.settings import Range

    kind = Annotated[float, Range(above=0, high=1)]
    assert coerce("5e-1", kind, "x.gamma") == 0.5
    for value, message in ((0, "x.gamma must be above 0 and at most 1, not 0.0"),
                           (2, "x.gamma must be above 0 and at most 1, not 2.0")):
        with pytest.raises(SettingsError, match=re.escape(message)):
            coerce(value, kind, "x.gamma")
