"""What `python -m stages.<name> --help` lists: every key of a params section with its type, its value in
params.yaml and the comment written beside it there."""

from __future__ import annotations

import dataclasses
import re
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path

import yaml

from pipeline.core.settings import NonEmpty, Range

_SECTION = re.compile(r"^([A-Za-z_]\w*):(.*)$")
_KEY = re.compile(r"^  ([A-Za-z_]\w*):(.*)$")
_COMMENT = re.compile(r"\s#\s?(.*)$")


def describe_type(kind: typing.Any) -> str:
    """A type of pipeline.core.config in words: 'integer, at least 1', 'one of a | b', 'list of strings'."""
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin is typing.Annotated:
        bounds = [m.describe() for m in args[1:] if isinstance(m, (Range, NonEmpty))]
        return ", ".join([describe_type(args[0]), *bounds])
    if origin is typing.Literal:
        return "one of " + " | ".join(str(a) for a in args)
    if origin in (list, tuple):
        return f"list of {_plural(describe_type(args[0]))}"
    if origin is dict:
        return f"mapping of names to {_plural(describe_type(args[1]))}"
    if dataclasses.is_dataclass(kind):
        return "mapping: " + ", ".join(f.name for f in dataclasses.fields(kind))
    names = {int: "integer", float: "number", bool: "true | false", str: "string", Path: "path"}
    return names.get(kind, getattr(kind, "__name__", str(kind)))


def _plural(words: str) -> str:
    if words.startswith(("one of", "list of", "mapping")):
        return f"({words})"
    head, sep, rest = words.partition(",")
    return head + "s" + sep + rest


def comments(path: Path) -> dict[str, dict[str, str]]:
    """The comment beside each key of each section in a params.yaml (continuation comment lines joined), and
    each section's own comment under the key ''."""
    out: dict[str, dict[str, str]] = {}
    section = key = None
    for line in Path(path).read_text().splitlines():
        top, sub = _SECTION.match(line), _KEY.match(line)
        if top:
            section, key = top[1], ""
            out[section] = {"": _comment(top[2])}
        elif sub and section:
            key = sub[1]
            out[section][key] = _comment(sub[2])
        elif section and key and line.lstrip().startswith("#") and line.startswith("   "):
            out[section][key] = (out[section][key] + " " + line.lstrip()[1:].strip()).strip()
        elif not line.startswith(" "):
            key = None
    return out


def _comment(rest: str) -> str:
    match = _COMMENT.search(" " + rest) if "#" in rest else None
    return match[1].strip() if match else ""


def section_help(name: str, kind: type, path: Path, choices: Mapping[str, Sequence[str]] | None = None) -> str:
    """The help text of section name (typed by the dataclass kind; choices: the names some dotted keys must be
    among): one entry per key."""
    values = (yaml.safe_load(Path(path).read_text()) or {}).get(name, {})
    notes = comments(path).get(name, {})
    hints = typing.get_type_hints(kind, include_extras=True)
    lines = [f"{name}:" + (f"  {notes['']}" if notes.get("") else "")]
    for f in dataclasses.fields(kind):
        if not f.init:
            continue
        value = yaml.safe_dump(values.get(f.name), default_flow_style=True, width=10**6).strip()
        value = value.removesuffix("...").strip()
        names = (choices or {}).get(f"{name}.{f.name}")
        among = f"; each one of {' | '.join(names)}" if names else ""
        lines.append(f"  {name}.{f.name} = {value}  ({describe_type(hints[f.name])}{among})")
        if notes.get(f.name):
            lines.append(f"      {notes[f.name]}")
    return "\n".join(lines)
