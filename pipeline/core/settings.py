"""Typed settings from params: a section's keys map to a dataclass's fields by name, each value coerced by the
field's type (so `render.fov_deg=1e-3`, which YAML reads as a string, arrives as a float); unknown and missing
keys are refused with the list of known ones."""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")
_TRUE, _FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


class SettingsError(ValueError):
    """A params value of the wrong type, an unknown key or a missing one, named by its dotted key."""


def _number(value: Any, key: str, kind: type) -> int | float:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise SettingsError(f"{key} must be {'an integer' if kind is int else 'a number'}, not {value!r}")
    try:
        number = float(value) if isinstance(value, str) else value
    except ValueError:
        raise SettingsError(f"{key} must be {'an integer' if kind is int else 'a number'}, not {value!r}") from None
    if not math.isfinite(number):
        raise SettingsError(f"{key} must be finite, not {value!r}")
    if kind is int:
        if number != int(number):
            raise SettingsError(f"{key} must be an integer, not {value!r}")
        return int(number)
    return float(number)


def _bool(value: Any, key: str) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in _TRUE + _FALSE:
        return value.lower() in _TRUE
    raise SettingsError(f"{key} must be true or false, not {value!r}")


def _sequence(value: Any, key: str, item: Any, container: type) -> list | tuple:
    if not isinstance(value, (list, tuple)):
        raise SettingsError(f"{key} must be a list such as [a, b] (brackets included), not {value!r}")
    return container(coerce(v, item, f"{key}[{i}]") for i, v in enumerate(value))


def _mapping(value: Any, key: str, item: Any) -> dict:
    if not isinstance(value, Mapping):
        raise SettingsError(f"{key} must be a mapping of names to values, not {value!r}")
    return {str(k): coerce(v, item, f"{key}.{k}") for k, v in value.items()}


def _literal(value: Any, key: str, choices: tuple) -> Any:
    for choice in choices:
        if value == choice or (isinstance(value, (int, float, str)) and str(value) == str(choice)):
            return choice
    raise SettingsError(f"{key} must be one of {', '.join(map(str, choices))}, not {value!r}")


def _str(value: Any, key: str) -> str:
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise SettingsError(f"{key} must be a string, not {value!r}")
    return str(value)


def _path(value: Any, key: str) -> Path:
    if not isinstance(value, str):
        raise SettingsError(f"{key} must be a path, not {value!r}")
    return Path(value)


_SCALARS = {int: lambda v, k: _number(v, k, int), float: lambda v, k: _number(v, k, float), bool: _bool, str: _str,
            Path: _path}


@dataclass(frozen=True)
class Range:
    """Bounds a number must keep, attached to a field's type as Annotated[int, Range(1)]: low and high are
    inclusive, above and below exclusive."""

    low: float | None = None
    high: float | None = None
    above: float | None = None
    below: float | None = None

    def describe(self) -> str:
        if self.low is not None and self.high is not None and self.above is None and self.below is None:
            return f"between {self.low:g} and {self.high:g}"
        parts = [f"at least {self.low:g}" if self.low is not None else "",
                 f"above {self.above:g}" if self.above is not None else "",
                 f"at most {self.high:g}" if self.high is not None else "",
                 f"below {self.below:g}" if self.below is not None else ""]
        return " and ".join(p for p in parts if p)

    def check(self, value: float, key: str) -> None:
        """Raise SettingsError naming key, value and the bounds when value lies outside them."""
        inside = ((self.low is None or value >= self.low) and (self.high is None or value <= self.high)
                  and (self.above is None or value > self.above) and (self.below is None or value < self.below))
        if not inside:
            raise SettingsError(f"{key} must be {self.describe()}, not {value!r}")


@dataclass(frozen=True)
class NonEmpty:
    """A list that must hold at least one item, attached as Annotated[list[int], NonEmpty()]."""

    def describe(self) -> str:
        return "at least one"

    def check(self, value: Any, key: str) -> None:
        """Raise SettingsError naming key when value is empty."""
        if not value:
            raise SettingsError(f"{key} must name at least one item, not {value!r}")


def coerce(value: Any, kind: Any, key: str) -> Any:
    """value as type kind (int, float, bool, str, Path, Literal, list/tuple/dict of those, a dataclass), inside
    the Range an Annotated type carries."""
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin is typing.Annotated:
        out = coerce(value, args[0], key)
        for mark in args[1:]:
            if isinstance(mark, (Range, NonEmpty)):
                mark.check(out, key)
        return out
    if kind in _SCALARS:
        return _SCALARS[kind](value, key)
    if origin is typing.Literal:
        return _literal(value, key, args)
    if origin in (list, tuple):
        return _sequence(value, key, args[0], origin)
    if origin is dict:
        return _mapping(value, key, args[1])
    if dataclasses.is_dataclass(kind):
        return typed(kind, value, key)
    raise TypeError(f"{key}: no coercion for the type {kind!r}")


def typed(cls: type[T], values: Any, section: str) -> T:
    """cls from values (a mapping of its fields' names): every key a field, every field without a default given."""
    if not isinstance(values, Mapping):
        raise SettingsError(f"{section} must be a mapping of keys to values, not {values!r}")
    hints = typing.get_type_hints(cls, include_extras=True)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise SettingsError(f"unknown parameter {section}.{unknown[0]} (known: {', '.join(sorted(fields))})")
    missing = [name for name, f in fields.items() if name not in values and f.default is dataclasses.MISSING
               and f.default_factory is dataclasses.MISSING]
    if missing:
        raise SettingsError(f"missing parameter {section}.{missing[0]} (known: {', '.join(sorted(fields))})")
    return cls(**{name: coerce(value, hints[name], f"{section}.{name}") for name, value in values.items()})


def check_choices(params: Mapping[str, Any], choices: Mapping[str, Sequence[str]]) -> None:
    """Raise SettingsError naming the key when the value at a dotted key of choices (each item, for a list) is not
    one of its names: choices that only the code knows, such as a registry's; sections params lacks are passed."""
    for dotted, names in choices.items():
        section, key = dotted.split(".", 1)
        if section not in params:
            continue
        value = getattr(params[section], key)
        many = isinstance(value, (list, tuple))
        for i, item in enumerate(value if many else [value]):
            if item not in names:
                where = f"{dotted}[{i}]" if many else dotted
                raise SettingsError(f"{where} must be one of {', '.join(names)}, not {item!r}")


def pick(cls: type[T], source: Any, **extra: Any) -> T:
    """cls filled by name from source's same-named attributes (a settings section), then from extra."""
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    given = {name: getattr(source, name) for name in names if hasattr(source, name)}
    return cls(**(given | extra))
