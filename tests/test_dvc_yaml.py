"""dvc.yaml lists, for every stage, each source file its command imports (so DVC reruns it when one changes)."""

from __future__ import annotations

import ast
from pathlib import Path

import yaml

from pipeline.splat import cpu

ROOT = Path(__file__).resolve().parents[1]
DATA_FILES = {"pipeline/splat/cpu.py": [str(p.relative_to(ROOT)) for p in cpu.SOURCES]}  # compiled, not imported


def _module_file(name: str) -> Path | None:
    base = ROOT.joinpath(*name.split("."))
    for candidate in (base / "__init__.py", base.with_suffix(".py")):
        if candidate.is_file():
            return candidate
    return None


def _imported_names(path: Path) -> set[str]:
    package = path.relative_to(ROOT).parent.parts
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = list(package[: len(package) - node.level + 1]) if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            names |= {module} | {f"{module}.{alias.name}" for alias in node.names}
    return {n for n in names if n.split(".")[0] in ("pipeline", "stages")}


def _packages(path: Path) -> list[Path]:
    """The __init__.py of every package above path, which Python runs before path."""
    parents = path.relative_to(ROOT).parents
    return [ROOT / d / "__init__.py" for d in parents if str(d) != "." and (ROOT / d / "__init__.py").is_file()]


def code_closure(module: str) -> set[str]:
    """Repository paths of every file module needs: its imports (and their packages' __init__), recursively."""
    seen: set[Path] = set()
    todo = [_module_file(module)]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        todo += [f for f in _packages(path) if f not in seen]
        for name in _imported_names(path):
            parts = name.split(".")
            todo += [f for i in range(1, len(parts) + 1) if (f := _module_file(".".join(parts[:i]))) and f not in seen]
    files = {str(p.relative_to(ROOT)) for p in seen}
    return files | {d for f in files for d in DATA_FILES.get(f, [])}


DVC_FILES = ("dvc.yaml", "inputs/dvc.yaml")  # the pipeline, and its fingerprint stage in a lock file of its own


def _stages() -> dict[str, dict]:
    """Every stage of the project's dvc.yaml files, by name."""
    return {name: body for f in DVC_FILES for name, body in yaml.safe_load((ROOT / f).read_text())["stages"].items()}


def stage_modules() -> dict[str, str]:
    """Each dvc.yaml stage's name and the module its command runs."""
    return {name: body.get("do", body)["cmd"].split("-m ")[1].split()[0] for name, body in _stages().items()}


def _code_deps(name: str) -> list[str]:
    body = _stages()[name]
    return [d for d in body.get("do", body)["deps"] if d.split("/")[0] in ("pipeline", "stages")]


def _covered(path: str, deps: list[str]) -> bool:
    return any(path == d or path.startswith(d.rstrip("/") + "/") for d in deps)


def test_every_stage_depends_on_all_the_code_it_imports():
    missing = {}
    for name, module in stage_modules().items():
        deps = _code_deps(name)
        missing[name] = sorted(f for f in code_closure(module) if not _covered(f, deps))
    assert not any(missing.values()), {k: v for k, v in missing.items() if v}


def test_no_stage_depends_on_code_it_does_not_import():
    unused = {}
    for name, module in stage_modules().items():
        needed = code_closure(module)
        unused[name] = [d for d in _code_deps(name) if not any(_covered(f, [d]) for f in needed)]
    assert not any(unused.values()), {k: v for k, v in unused.items() if v}


def test_the_closure_follows_relative_lazy_and_package_imports():
    closure = code_closure("stages.fit_objects")
    assert {"stages/__init__.py", "pipeline/core/cli.py", "pipeline/__init__.py", "pipeline/splat/__init__.py",
            "pipeline/splat/csrc/project.cpp", "pipeline/splat/csrc/sh.cpp",
            "pipeline/splat/csrc/rasterize.cpp"} <= closure
    assert "pipeline/report/page.py" not in closure


def _dependents(path: str) -> set[str]:
    """The stages whose dvc.yaml deps cover path: those DVC reruns when it changes."""
    return {name for name in stage_modules() if _covered(path, _code_deps(name))}


def test_only_the_stages_that_read_ycb_rerun_when_its_reader_changes():
    assert _dependents("pipeline/ingest/ycb.py") == {"synthesize", "ingest"}  # synthesize.mesh_root reads YCB too


def test_no_stage_before_train_reruns_when_the_training_data_loader_changes():
    assert _dependents("pipeline/model/data.py") <= {"train", "evaluate", "simulate", "report"}


def test_dvc_yaml_lists_each_package_but_pipeline_core_once_per_stage():
    lines = sum(len([d for d in _code_deps(name) if not d.startswith("pipeline/core/")]) for name in stage_modules()
                if name != "inputs")  # inputs came after
    assert lines <= 110, f"{lines} code-dep lines in dvc.yaml besides pipeline/core's (at most 110)"


def test_an_edit_to_one_module_of_pipeline_core_reruns_only_the_stages_that_import_it():
    """pipeline/core is listed module by module: with the folder listed whole, every edit of it reran all
    fourteen stages."""
    assert _dependents("pipeline/core/stats.py") == {"simulate", "compare"}
    assert _dependents("pipeline/core/shards.py") == {"render", "render_merge", "fit_objects", "fit_objects_merge"}
    assert len(_dependents("pipeline/core/cli.py")) == len(stage_modules()) == 14


NOT_OUTPUTS = {"workers"}  # keys that say how work runs, not what it writes: no stage's DVC params


def _stage_params() -> dict[str, list[str]]:
    return {name: body.get("do", body).get("params", []) for name, body in _stages().items()}


def test_changing_how_many_workers_run_reruns_no_stage():
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    for stage, listed in _stage_params().items():
        for entry in listed:
            section, _, key = entry.partition(".")
            assert key not in NOT_OUTPUTS, (stage, entry)
            assert key or not NOT_OUTPUTS & set(params.get(section) or {}), (
                f"{stage} depends on the whole {section} section, {sorted(NOT_OUTPUTS)} included: list its keys")


def test_each_stage_depends_on_every_key_of_its_own_section_that_changes_outputs():
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    for stage, listed in _stage_params().items():
        section = stage_modules()[stage].split(".")[-1]
        if section == "shards" or section in listed:
            continue
        expected = {f"{section}.{k}" for k in params[section] if k not in NOT_OUTPUTS}
        assert expected <= set(listed), (stage, sorted(expected - set(listed)))
