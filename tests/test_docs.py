"""Every fenced block of README.md and docs/ has a known kind, and each command block is run or says why not; every
repository path, module, symbol and params key the documents name exists."""

from __future__ import annotations

import importlib
import re
import subprocess
from dataclasses import dataclass
from pathlib import PurePosixPath

import pytest
import yaml

from pipeline.core.config import Variant
from pipeline.core.settings import typed
from tests.conftest import ROOT

COMMANDS = ("bash", "python", "sql")  # run by tests/test_pipeline_e2e.py on the tiny run's outputs
TEXT = ("yaml", "text")  # not commands: a params fragment (checked below) or a file tree
FENCE = re.compile(r"^```(\S*)\n(.*?)^```$", re.S | re.M)
NOT_RUN = re.compile(r"<!-- not run by the tests: (.*?) -->")


@dataclass(frozen=True)
class Block:
    """One fenced block: its document and first line, its language tag, its text and, if it is not run, why."""

    document: str
    line: int
    lang: str
    code: str
    not_run: str | None

    @property
    def where(self) -> str:
        return f"{self.document}:{self.line}"


def documents() -> list[str]:
    """README.md and every Markdown page under docs/, relative to the root."""
    return ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md"))]


GUIDES = ("README.md", "docs/guide.md", "docs/browse.md")  # the pages a user follows command by command


def blocks() -> list[Block]:
    """Every fenced block of the documents, with the reason given in a marker on the line before it."""
    found = []
    for name in documents():
        text = (ROOT / name).read_text()
        for match in FENCE.finditer(text):
            before = text[:match.start()].rstrip("\n").rsplit("\n", 1)[-1]
            reason = NOT_RUN.fullmatch(before.strip())
            line = text.count("\n", 0, match.start()) + 1
            found.append(Block(name, line, match.group(1), match.group(2), reason.group(1) if reason else None))
    return found


def commands() -> list[Block]:
    """The command blocks the end-to-end test runs."""
    return [b for b in blocks() if b.lang in COMMANDS and b.not_run is None]


def test_every_block_is_a_command_or_text():
    unknown = [f"{b.where} ({b.lang or 'no language'})" for b in blocks() if b.lang not in COMMANDS + TEXT]
    assert not unknown, f"tag each fence with one of {COMMANDS + TEXT}: {unknown}"


def test_markers_sit_on_command_blocks_and_give_a_reason():
    marked = [b for b in blocks() if b.not_run is not None]
    assert all(b.lang in COMMANDS and len(b.not_run) > 20 for b in marked), marked
    for name in documents():
        text = (ROOT / name).read_text()
        lines = re.findall(r"^<!-- not run by the tests", text, flags=re.M)  # each one right above a fence
        assert len(lines) == sum(b.document == name for b in marked), name


def test_every_guide_has_commands_that_run():
    assert {b.document for b in commands()} >= set(GUIDES)


CODE = re.compile(r"`([^`\n]+)`")
MODULE = re.compile(r"python -m ((?:\w+\.)*\w+)(?=$|[\s)\]'\",;])")  # not a placeholder (stages.<name>)
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
OUTPUTS = ("data/", "models/", "study/data/", "study/models/", "dvc_plots/", "/", "~", "$", "..", ".venv",
           ".dvc/cache", ".cache")  # what a clean clone lacks until a run writes it, and paths outside the repository
FILES = ("README.md", "params.yaml", "dvc.yaml", "dvc.lock", "setup.sh", "requirements.txt", "constraints.txt",
         "pyproject.toml")
EXTENSIONS = ("py", "ply", "json", "yaml", "parquet", "png", "npy", "npz", "obj", "mtl", "md", "txt", "pkl", "pth",
              "xml", "html", "lock", "toml", "sh", "safetensors", "urdf", "glb", "cpp")
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())


def _spans() -> list[tuple[str, str]]:
    """(document, text) of every inline code span, and of every `python -m` module in the fenced blocks."""
    out = []
    for name in documents():
        text = (ROOT / name).read_text()
        prose = FENCE.sub("", text)
        out += [(name, m) for m in CODE.findall(prose)]
        out += [(name, f"python -m {m}") for b in FENCE.finditer(text) for m in MODULE.findall(b.group(2))]
    return out


def _tracked() -> set[str]:
    """The repository's files (tracked, or new and not ignored) and their folders."""
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.split()
    return set(listed) | {str(p) for f in listed for p in PurePosixPath(f).parents}


def _repo_path(span: str) -> str | None:
    """span as a repository path, or None when it is not one (a placeholder, an output, a command, a glob)."""
    span = span.rstrip("/")
    if span.startswith(OUTPUTS) or not re.fullmatch(r"[\w./-]+", span):
        return None
    if span in FILES or ("/" in span and (ROOT / span.split("/")[0]).exists()):
        return span
    return None


def _module(name: str) -> bool:
    try:
        importlib.import_module(name)
    except ModuleNotFoundError:
        return False
    return True


def _symbol(dotted: str) -> bool:
    """Whether dotted (module.attribute...) names something: the longest importable module, then attributes."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        if _module(".".join(parts[:cut])):
            node = importlib.import_module(".".join(parts[:cut]))
            for attr in parts[cut:]:
                if not hasattr(node, attr):
                    return False
                node = getattr(node, attr)
            return True
    return False


def _param_key(span: str) -> str | None:
    """span as a params key (section.key, variants.<name>.<field>, optionally =value or :value), or None."""
    match = re.fullmatch(r"([a-z_]+)\.([a-z_0-9]+)(?:\.([a-z_0-9]+))?(?:[=:].*)?", span)
    if not match or match[1] not in PARAMS or match[2] in EXTENSIONS:
        return None
    return ".".join(p for p in match.groups() if p)


def _param_exists(key: str) -> bool:
    section, *rest = key.split(".")
    node = PARAMS[section]
    if section == "variants":
        return not rest or rest[0] in node and (len(rest) < 2 or rest[1] in node[rest[0]])
    return rest[0] in node and len(rest) == 1


def test_every_repository_path_the_documents_name_exists():
    tracked = _tracked()
    missing = sorted({f"{doc}: {p}" for doc, span in _spans() if (p := _repo_path(span)) and p not in tracked})
    assert not missing, missing


def test_every_link_between_the_documents_leads_somewhere():
    broken = []
    for name in documents():
        for target in LINK.findall((ROOT / name).read_text()):
            if not target.startswith(("http://", "https://")) and not ((ROOT / name).parent / target).exists():
                broken.append(f"{name}: {target}")
    assert not broken, broken


def test_every_module_and_symbol_the_documents_name_exists():
    wrong = []
    for doc, span in _spans():
        for module in MODULE.findall(span):
            wrong += [] if _module(module) else [f"{doc}: python -m {module}"]
        if re.fullmatch(r"(pipeline|stages|tools|benchmarks|tests)(\.\w+)+", span) and not _symbol(span):
            wrong.append(f"{doc}: {span}")
    assert not wrong, sorted(set(wrong))


def test_every_params_key_the_documents_name_exists():
    wrong = sorted({f"{doc}: {span}" for doc, span in _spans() if (k := _param_key(span)) and not _param_exists(k)})
    assert not wrong, wrong


@pytest.mark.parametrize("span, kind", [("pipeline/sim/hands.py", "path"), ("render.size=512", "param"),
                                        ("pipeline.sim.hands.HANDS", "symbol"), ("hand.ply", None),
                                        ("data/tables/objects.parquet", None), ("shard-<k>/", None)])
def test_the_checks_tell_paths_params_and_symbols_apart(span, kind):
    found = ("path" if _repo_path(span) else "param" if _param_key(span) else
             "symbol" if span.startswith("pipeline.") and _symbol(span) else None)
    assert found == kind


def test_yaml_blocks_are_valid_variants():
    fragments = [yaml.safe_load(b.code) for b in blocks() if b.lang == "yaml"]
    assert fragments
    for fragment in fragments:
        for name, values in fragment.items():
            assert isinstance(typed(Variant, values, f"variants.{name}"), Variant)
