"""Reading params.yaml's sections, with `key=value` overrides spelled as for `dvc exp run -S`, as plain values or
as the typed sections of pipeline.core.config."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import yaml

from pipeline.core.config import MAPPINGS, SECTIONS
from pipeline.core.settings import coerce, typed

ENV_FALLBACKS = {  # params that fall back to an environment variable when left empty
    "ingest.graspxl_root": "GRASPLAT_GRASPXL_ROOT",
    "ingest.ycb_root": "GRASPLAT_YCB_ROOT",
    "hand.model": "GRASPLAT_MANO_MODEL",
    "train.dinov2_checkpoint": "GRASPLAT_DINOV2",
    "train.dvt_checkpoint": "GRASPLAT_DVT",
}


class ParamsError(ValueError):
    """A bad override or a missing params section."""


def _set_dotted(tree: dict, key: str, value: Any) -> None:
    node = tree
    parts = key.split(".")
    for depth, part in enumerate(parts[:-1]):
        if not isinstance(node.get(part), dict):
            where = "sections" if depth == 0 else "known here"
            raise ParamsError(f"unknown parameter '{key}' ({where}: {', '.join(sorted(node))})")
        node = node[part]
    if parts[-1] not in node:
        where = "sections" if len(parts) == 1 else "known here"
        raise ParamsError(f"unknown parameter '{key}' ({where}: {', '.join(sorted(node))})")
    node[parts[-1]] = value


def apply_overrides(params: dict, overrides: list[str]) -> dict:
    """A copy of params with each 'dotted.key=value' applied; values are parsed as YAML scalars."""
    out = copy.deepcopy(params)
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ParamsError(f"override '{item}' is not of the form key=value")
        try:
            value = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError as exc:
            raise ParamsError(f"override '{item}': the value is not valid YAML ({exc.problem})") from None
        _set_dotted(out, key.strip(), value)
    return out


def load_sections(sections: tuple[str, ...], overrides: list[str], path: Path = Path("params.yaml")) -> dict:
    """The named params sections after overrides, with empty env-backed paths filled from the environment."""
    params = apply_overrides(yaml.safe_load(Path(path).read_text()) or {}, overrides)
    out = {}
    for section in sections:
        if section not in params:
            raise ParamsError(f"{path} has no '{section}' section")
        if not isinstance(params[section], dict):
            raise ParamsError(f"{section} must be a mapping of keys to values, not {params[section]!r}")
        out[section] = dict(params[section])
    for dotted, env in ENV_FALLBACKS.items():
        sec, key = dotted.split(".")
        if sec in out and not out[sec].get(key):
            out[sec][key] = os.environ.get(env, "")
    return out


def load_settings(sections: tuple[str, ...], overrides: list[str], path: Path = Path("params.yaml")) -> dict:
    """The named sections after overrides (see load_sections), each as its typed dataclass of
    pipeline.core.config (a mapping section as a dict of them); raises ValueError naming a bad key or value."""
    raw = load_sections(sections, overrides, path)
    return {name: coerce(values, dict[str, SECTIONS[name]], name) if name in MAPPINGS
            else typed(SECTIONS[name], values, name) for name, values in raw.items()}
