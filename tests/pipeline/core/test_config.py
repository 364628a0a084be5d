"""params.yaml is the one source of the pipeline's defaults: every section has a type, and no library dataclass
that the code fills from a section by name has a default that contradicts it."""

import ast
import dataclasses
import importlib
import typing

import pytest
import yaml

from pipeline.core import config
from pipeline.core.params import load_settings
from pipeline.objects.families import DEFAULT_FAMILIES
from pipeline.sim.hands import HANDS
from pipeline.splat.render import BACKENDS
from tests.conftest import ROOT

PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())
SECTION_OF = {kind.__name__: name for name, kind in config.SECTIONS.items()}  # config type -> its section
FILLERS = ("pipeline/core/cli.py", "pipeline/core/settings.py")  # where filling by name is defined, not used


def _stage_name(tree: ast.Module) -> str | None:
    """The section a stage module opens (its open_stage call's first argument)."""
    return next((n.args[0].value for n in ast.walk(tree) if isinstance(n, ast.Call) and
                 isinstance(n.func, ast.Name) and n.func.id == "open_stage"), None)


def _annotations(tree: ast.Module) -> dict[str, str]:
    """Every function argument's annotation name in the module, by argument name."""
    return {a.arg: a.annotation.id for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.Lambda))
            for a in n.args.args if isinstance(getattr(a, "annotation", None), ast.Name)}


def _section(call: ast.Call, tree: ast.Module) -> str | None:
    """The section a call fills its class from: stage.settings(Cls[, "section"]) in a stage module, or
    pick(Cls, section) where section is an argument annotated with a config type."""
    if isinstance(call.func, ast.Attribute):
        return call.args[1].value if len(call.args) > 1 else _stage_name(tree)
    source = call.args[1]
    return SECTION_OF.get(_annotations(tree).get(source.id, "")) if isinstance(source, ast.Name) else None


def _imports_pick(tree: ast.Module) -> bool:
    return any(isinstance(n, ast.ImportFrom) and n.module == "pipeline.core.settings" and
               any(a.name == "pick" for a in n.names) for n in ast.walk(tree))


def _filled_by_name() -> dict[str, set[type]]:
    """section -> the library settings the code fills from it by name (every pick and stage.settings call in
    stages/ and pipeline/), and each config type that carries defaults of its own."""
    out = {name: {kind} for name, kind in config.SECTIONS.items() if dataclasses.is_dataclass(kind) and any(
        f.default is not dataclasses.MISSING for f in dataclasses.fields(kind))}
    for path in sorted([*(ROOT / "stages").glob("*.py"), *(ROOT / "pipeline").rglob("*.py")]):
        rel = str(path.relative_to(ROOT))
        tree = ast.parse(path.read_text())
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and rel not in FILLERS and (
            (isinstance(n.func, ast.Name) and n.func.id == "pick" and _imports_pick(tree)) or (
             isinstance(n.func, ast.Attribute) and
             n.func.attr == "settings" and isinstance(n.func.value, ast.Name) and n.func.value.id == "stage"))]
        for call in calls:
            section = _section(call, tree)
            assert section in config.SECTIONS and isinstance(call.args[0], ast.Name), (
                f"{rel}:{call.lineno}: fill settings as stage.settings(Cls[, 'section']) or pick(Cls, section) "
                "with section annotated by its pipeline.core.config type")
            module = importlib.import_module(rel.removesuffix(".py").replace("/", "."))
            out.setdefault(section, set()).add(getattr(module, call.args[0].id))
    return out


FILLED_BY_NAME = _filled_by_name()


def test_the_settings_filled_by_name_are_found_in_the_code():
    assert {"compute", "synthesize", "ingest", "render", "fit_objects", "fit_hand", "collision", "train",
            "simulate"} <= set(FILLED_BY_NAME)
    assert len(FILLED_BY_NAME["synthesize"]) == 2 and len(FILLED_BY_NAME["simulate"]) == 2


def test_every_section_has_a_type_and_params_yaml_loads_into_all_of_them():
    assert set(PARAMS) == set(config.SECTIONS)
    typed = load_settings(tuple(config.SECTIONS), [], ROOT / "params.yaml")
    assert typed["shards"].count == len(PARAMS["shards"]["ids"])
    assert set(typed["variants"]) == set(PARAMS["variants"]) and typed["train"].variant in typed["variants"]


@pytest.mark.parametrize("section", sorted(FILLED_BY_NAME))
def test_no_library_default_contradicts_params_yaml(section):
    values = PARAMS[section]
    for cls in sorted(FILLED_BY_NAME[section], key=lambda c: c.__name__):
        shared = [f for f in dataclasses.fields(cls) if f.name in values]
        assert shared, f"{cls.__name__} takes nothing from {section}"
        for f in shared:
            if f.default is not dataclasses.MISSING:
                assert f.default == values[f.name], f"{cls.__name__}.{f.name} = {f.default!r}, params.yaml " \
                                                    f"{section}.{f.name} = {values[f.name]!r}"


def test_the_choices_of_the_types_are_the_code_s():
    assert set(typing.get_args(config.Backend)) <= set(BACKENDS)
    assert set(PARAMS["simulate"]["hands"]) <= set(HANDS)  # the rest of simulate.hands: the stage's choices


def test_the_catalog_s_default_families_are_params_yaml_s():
    assert list(DEFAULT_FAMILIES) == PARAMS["synthesize"]["families"]


def test_a_negative_train_objects_is_refused_before_any_work():
    with pytest.raises(ValueError, match="variants.full.train_objects must be at least 0, not -2"):
        load_settings(("variants",), ["variants.full.train_objects=-2"], ROOT / "params.yaml")
