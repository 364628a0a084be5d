"""Every fenced block of README.md and docs/*.md has a known kind, and each command block is run or says why not."""

from __future__ import annotations

import re
from dataclasses import dataclass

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
    """README.md and every docs/*.md, relative to the root."""
    return ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))]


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


def test_the_commands_cover_every_document():
    assert {b.document for b in commands()} == set(documents())


def test_yaml_blocks_are_valid_variants():
    fragments = [yaml.safe_load(b.code) for b in blocks() if b.lang == "yaml"]
    assert fragments
    for fragment in fragments:
        for name, values in fragment.items():
            assert isinstance(typed(Variant, values, f"variants.{name}"), Variant)
