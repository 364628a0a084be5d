"""Every stage's command line types its params: numbers written as YAML reads strings ('1e-3', '1e2') arrive as
numbers, and a value of the wrong type fails before any work with one line naming the key."""

import dataclasses
import importlib
import os
import shutil
import subprocess
import sys
import typing

import pytest

from pipeline.core import config, tables
from pipeline.core.cli import stage_params
from pipeline.core.params_help import comments, describe_type
from pipeline.core.settings import NonEmpty, Range, SettingsError
from pipeline.sim.hands import HANDS
from pipeline.steps.ingest import ingest
from tests.conftest import ROOT
from tests.stages.test_ingest_stage import exit_line, run_stage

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
def test_a_value_out_of_range_or_malformed_fails_before_any_work(override, message, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert exit_line("render", override, capsys=capsys) == (2, f"error: {message}")


def test_the_command_line_exits_with_status_2_and_one_line():
    res = run_stage("render", "render.size=-5")
    assert res.returncode == 2 and res.stderr.strip().splitlines() == [
        "error: render.size must be between 8 and 4096, not -5"]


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
def test_a_value_of_the_wrong_type_fails_before_any_work(stage, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    section = NUMBERS_FROM.get(stage, stage)
    key, (_, kind) = next(iter(_numeric_overrides(section).items()))
    expected = f"error: {section}.{key} must be {'an integer' if kind is int else 'a number'}, not 'abc'"
    assert exit_line(stage, f"{section}.{key}=abc", capsys=capsys) == (2, expected)


MALFORMED = [  # stage, override, exit status, the start of its one line
    ("fit_objects", "fit_objects.iterations=abc", 2, "error: fit_objects.iterations must be an integer, not 'abc'"),
    ("fit_objects", "fit_objects.backend=gpu", 2, "error: fit_objects.backend must be one of auto, gsplat, cpu"),
    ("fit_objects", "fit_objects.sh_degree=5", 2, "error: fit_objects.sh_degree must be between 0 and 3, not 5"),
    ("fit_objects", "fit_objects.only=mug_003", 2, "error: fit_objects.only must be a list such as [a, b]"),
    ("fit_objects", "fit_objects.splits=[]", 2, "error: fit_objects.splits must name at least one item, not []"),
    ("fit_objects", "fit_objects.splits=[holdout]", 2, "error: fit_objects.splits[0] must be one of train, val"),
    ("fit_objects", "fit_objects.workers=0", 2, "error: fit_objects.workers must be at least 1, not 0"),
    ("train", "train.seeds=[]", 2, "error: train.seeds must name at least one item, not []"),
    ("train", "train.lr=-1", 2, "error: train.lr must be above 0, not -1.0"),
    ("train", "train.val_img=some", 2, "error: train.val_img must be one of all, photometric, none, not 'some'"),
    ("train", "train.variant=nosuch", 1, "train failed: train.variant 'nosuch' is not one of params.yaml's variants"),
    ("train", "variants.full.backbone=vit", 2, "error: variants.full.backbone must be one of pretrained, small"),
    ("train", "variants.full.train_objects=-2", 2, "error: variants.full.train_objects must be at least 0, not -2"),
    ("ingest", "ingest.test_fraction=1.5", 2, "error: ingest.test_fraction must be at least 0 and below 1, not 1.5"),
    ("ingest", "ingest.graspxl_convention=sideways", 2, "error: ingest.graspxl_convention must be one of original"),
    ("synthesize", "synthesize.families=[]", 2, "error: synthesize.families must name at least one item, not []"),
    ("synthesize", "synthesize.simulated_check=maybe", 2, "error: synthesize.simulated_check must be one of hold"),
    ("simulate", "simulate.hands=[barrett]", 2, "error: simulate.hands[0] must be one of mano_capsule, softhand, "
     "shadow, allegro"),
    ("simulate", "simulate.hands=[]", 2, "error: simulate.hands must name at least one item, not []"),
    ("simulate", "simulate.variants=[nosuch]", 1, "simulate failed: simulate.variants ['nosuch'] and baselines_from"),
    ("simulate", "simulate.hands=[shadow]", 1, "simulate failed: simulate.hands names shadow, which needs "
     "simulate.menagerie_root"),
    ("render", "shards.ids=[1]", 2, "error: shards.ids must be 0 .. count-1 in order"),
    ("render", "nosuch.key=1", 2, "error: unknown parameter 'nosuch.key' (sections: collision, compare, compute"),
    ("render", "render.nokey=1", 2, "error: unknown parameter 'render.nokey' (known here: fov_deg, grasp_views"),
    ("render", "render=1", 2, "error: render must be a mapping of keys to values, not 1"),
    ("fit_hand", "hand.cache_npz=maybe", 2, "error: hand.cache_npz must be true or false, not 'maybe'"),
    ("compare", "compare.reference=nosuch", 1, "compare failed: compare.reference 'nosuch' is not one of the variants"),
    ("report", "report.backend=gpu", 2, "error: report.backend must be one of auto, gsplat, cpu, reference"),
]


@pytest.mark.parametrize("stage, override, status, start", MALFORMED, ids=[row[1] for row in MALFORMED])
def test_each_malformed_value_exits_with_one_line_naming_its_key(stage, override, status, start, capsys,
                                                                 monkeypatch):
    monkeypatch.chdir(ROOT)
    code, line = exit_line(stage, override, capsys=capsys)
    assert code == status and line.startswith(start), (code, line)


def test_a_menagerie_root_without_the_hand_names_the_file_it_looked_for(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(ROOT)
    code, line = exit_line("simulate", "simulate.hands=[allegro]", f"simulate.menagerie_root={tmp_path}",
                            capsys=capsys)
    assert code == 1 and line.startswith(f"simulate failed: {tmp_path}/wonik_allegro/right_hand.xml: no allegro "
                                         "hand model here; set simulate.menagerie_root"), line


@pytest.mark.parametrize("stage", [s for s in STAGES if s in config.SECTIONS and s not in config.MAPPINGS])
def test_help_lists_every_key_with_its_type_value_and_comment(stage, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    module = importlib.import_module(f"stages.{stage}")
    with pytest.raises(SystemExit) as exit_info:
        module.main(["--help"])
    out = capsys.readouterr().out
    assert exit_info.value.code == 0
    cls, notes = config.SECTIONS[stage], comments(ROOT / "params.yaml")[stage]
    hints = typing.get_type_hints(cls, include_extras=True)
    for f in dataclasses.fields(cls):
        assert f"  {stage}.{f.name} = " in out and f"({describe_type(hints[f.name])}" in out, f.name
        assert notes.get(f.name, "") in out


def test_help_lists_the_registry_s_names_where_a_key_must_be_one_of_them(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    with pytest.raises(SystemExit):
        importlib.import_module("stages.simulate").main(["--help"])
    assert f"(list of strings, at least one; each one of {' | '.join(HANDS)})" in capsys.readouterr().out


def test_help_shows_types_in_words():
    assert describe_type(config.Count) == "integer, at least 1"
    assert describe_type(typing.Annotated[list[config.SplitName], NonEmpty()]) == (
        "list of (one of train | val | test | zeroshot), at least one")
    assert describe_type(config.Fraction) == "number, at least 0 and below 1"


def test_shards_help_exits_0():
    res = subprocess.run([sys.executable, "-m", "stages.shards", "--help"], cwd=ROOT, capture_output=True,
                         text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert res.returncode == 0 and "python -m stages.shards {render|fit_objects}" in res.stdout


@pytest.mark.parametrize("stage, missing, maker", [
    ("render", "data/tables/objects.parquet", "ingest"),
    ("fit_hand", "data/renders/views.parquet", "render_merge"),
    ("train", "data/tables/grasps.parquet", "ingest"),
    ("compare", "data/predictions/full.parquet", "evaluate@full"),
    ("shards", "data/shards/render/shard-0", "render@0"),
])
def test_a_stage_run_before_its_inputs_names_the_file_and_the_command_that_makes_it(stage, missing, maker,
                                                                                   tmp_path, capsys,
                                                                                   monkeypatch):
    for name in ("params.yaml", "dvc.yaml"):
        shutil.copy(ROOT / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    args = ["render"] if stage == "shards" else []
    assert exit_line(stage, *args, capsys=capsys) == (
        1, f"{stage} failed: {missing} does not exist: make it with `dvc repro {maker}`")


@pytest.fixture
def example_tables(graspxl_example, open_hand, tmp_path):
    """The GraspXL example's tables, and an empty views table, under tmp_path/tables."""
    result = ingest(graspxl_example, "original", None, "auto", open_hand, 0.005, 0.2, graspxl_example)
    for name in ("objects", "sequences", "grasps"):
        tables.write_table(getattr(result, name), tmp_path / "tables" / f"{name}.parquet")
    views = tables.build_table(tables.VIEWS, tables.rows_to_columns(tables.VIEWS, []))
    tables.write_table(views, tmp_path / "tables" / "views.parquet")
    return tmp_path / "tables"


def test_a_selection_of_no_object_is_an_error(example_tables, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    code, line = exit_line("fit_objects", f"fit_objects.tables_dir={example_tables}",
                            f"fit_objects.renders_dir={example_tables}", f"fit_objects.out_dir={tmp_path / 'f'}",
                            "fit_objects.splits=[zeroshot]", capsys=capsys)
    assert (code, line) == (1, "fit_objects failed: fit_objects.splits ['zeroshot'] and fit_objects.only [] select "
                               "no object of the objects table that has a grasp")


def test_an_id_that_is_not_an_object_is_an_error_naming_the_key(example_tables, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    code, line = exit_line("render", f"render.tables_dir={example_tables}", f"render.out_dir={tmp_path / 'r'}",
                            "render.only=[nosuch_001]", capsys=capsys)
    assert code == 1 and line.startswith("render failed: render.only names 1 object ids that are not in the objects "
                                         "table: nosuch_001 (known: "), line
