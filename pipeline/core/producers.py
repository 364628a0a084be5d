"""Which dvc.yaml stage writes a path: a stage run before its inputs exist names the command that makes them."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

_VAR = re.compile(r"\$\{([^}]+)\}")


def _lookup(name: str, params: dict, local: dict) -> Any:
    if name in local:
        return local[name]
    node: Any = params
    for part in name.split("."):
        node = node[part]
    return node


def _resolve(text: str, params: dict, local: dict) -> str:
    return _VAR.sub(lambda m: str(_lookup(m[1].strip(), params, local)), text)


def _written(body: dict) -> list[str]:
    """The paths a stage's body declares as outs, metrics and plots (unresolved)."""
    paths = []
    for kind in ("outs", "metrics", "plots"):
        for entry in body.get(kind) or []:
            paths.extend(entry if isinstance(entry, dict) else [entry])
    return paths


def stage_outputs(dvc_yaml: Path, params_yaml: Path) -> dict[str, list[Path]]:
    """Every stage of dvc_yaml (foreach expanded: render@0, train@full) and the paths it writes."""
    stages = (yaml.safe_load(Path(dvc_yaml).read_text()) or {}).get("stages", {})
    params = yaml.safe_load(Path(params_yaml).read_text()) or {}
    out: dict[str, list[Path]] = {}
    for name, body in stages.items():
        if "foreach" not in body:
            out[name] = [Path(_resolve(p, params, {})) for p in _written(body)]
            continue
        items = _lookup(_VAR.fullmatch(body["foreach"].strip())[1], params, {})
        pairs = items.items() if isinstance(items, dict) else ((item, item) for item in items)
        for key, item in pairs:
            local = {"key": key, "item": item}
            out[f"{name}@{key}"] = [Path(_resolve(p, params, local)) for p in _written(body["do"])]
    return out


def producer_of(path: str | Path, dvc_yaml: Path = Path("dvc.yaml"),
                params_yaml: Path = Path("params.yaml")) -> str | None:
    """The stage that writes path (itself, or a folder holding it), None when no stage does or dvc.yaml is absent."""
    target = Path(path)
    if target.is_absolute():
        try:
            target = target.relative_to(Path.cwd())
        except ValueError:
            return None
    try:
        outputs = stage_outputs(dvc_yaml, params_yaml)
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return None
    for stage, paths in outputs.items():
        if any(target == p or p in target.parents for p in paths):
            return stage
    return None
