"""Reading a stage's params.yaml section, with `key=value` overrides spelled as for `dvc exp run -S`."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import yaml

ENV_FALLBACKS = {  # params that fall back to an environment variable when left empty
    "ingest.graspxl_root": "GRASPLAT_GRASPXL_ROOT",
    "ingest.ycb_root": "GRASPLAT_YCB_ROOT",
    "hand.model": "GRASPLAT_MANO_MODEL",
}


class ParamsError(ValueError):
    """A bad override or a missing params section."""


def _set_dotted(tree: dict, key: str, value: Any) -> None:
    node = tree
    parts = key.split(".")
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            raise ParamsError(f"unknown parameter '{key}'")
        node = node[part]
    if parts[-1] not in node:
        known = ", ".join(sorted(node))
        raise ParamsError(f"unknown parameter '{key}' (known here: {known})")
    node[parts[-1]] = value


def apply_overrides(params: dict, overrides: list[str]) -> dict:
    """A copy of params with each 'dotted.key=value' applied; values are parsed as YAML scalars."""
    out = copy.deepcopy(params)
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ParamsError(f"override '{item}' is not of the form key=value")
        _set_dotted(out, key.strip(), yaml.safe_load(raw) if raw.strip() else "")
    return out


def load_sections(sections: tuple[str, ...], overrides: list[str], path: Path = Path("params.yaml")) -> dict:
    """The named params sections after overrides, with empty env-backed paths filled from the environment."""
    params = apply_overrides(yaml.safe_load(Path(path).read_text()) or {}, overrides)
    out = {}
    for section in sections:
        if section not in params:
            raise ParamsError(f"{path} has no '{section}' section")
        out[section] = dict(params[section])
    for dotted, env in ENV_FALLBACKS.items():
        sec, key = dotted.split(".")
        if sec in out and not out[sec].get(key):
            out[sec][key] = os.environ.get(env, "")
    return out


def load_section(section: str, overrides: list[str], path: Path = Path("params.yaml")) -> dict:
    """One params section after overrides (see load_sections)."""
    return load_sections((section,), overrides, path)[section]
