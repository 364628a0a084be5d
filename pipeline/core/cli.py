"""The command line every stage module shares: `python -m stages.<name> [key=value ...]`."""

from __future__ import annotations

import argparse
import logging
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from pipeline.core import executor
from pipeline.core.config import MAPPINGS, SECTIONS
from pipeline.core.params import ParamsError, load_sections, load_settings
from pipeline.core.params_help import section_help
from pipeline.core.producers import producer_of
from pipeline.core.progress import clock, configure_logging
from pipeline.core.settings import check_choices, pick, typed

T = TypeVar("T")


def keys_help(name: str, shared: tuple[str, ...], path: Path,
              choices: Mapping[str, Sequence[str]] | None = None) -> str:
    """--help's list of the keys of section name (type, value in params.yaml, comment; choices: the names some keys
    must be among) and the other sections read."""
    usage = f"Override any key as {name}.<key>=<value> (YAML values; lists with brackets: key=[a, b])."
    others = [s for s in shared if s != name]
    also = f"It also reads params.yaml's sections {', '.join(others)}." if others else ""
    if name not in SECTIONS or name in MAPPINGS:
        return "\n\n".join(p for p in (usage, also) if p)
    try:
        keys = section_help(name, SECTIONS[name], path, choices)
    except (OSError, ValueError) as exc:
        keys = f"(the keys' values and notes come from {path}, which could not be read here: {exc})"
    return "\n\n".join(p for p in (usage, keys, also) if p)


def stage_params(name: str, doc: str, argv: list[str] | None, shared: tuple[str, ...] = (),
                 choices: Mapping[str, Sequence[str]] | None = None) -> dict:
    """Parse `key=value` overrides for stage name; returns its typed params section (and the shared ones) by name,
    or exits with status 2 and one line naming the bad key or value. choices: for dotted keys, the names their
    value (or each item of it) must be among, known only to the code (a registry)."""
    parser = argparse.ArgumentParser(prog=f"python -m stages.{name}", description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=keys_help(name, shared, Path("params.yaml"), choices))
    parser.add_argument("overrides", nargs="*", metavar="key=value")
    args = parser.parse_args(argv)
    configure_logging()
    try:
        params = load_settings((name, *shared), args.overrides)
        check_choices(params, choices or {})
        executor.configure(_compute(args.overrides))
    except ValueError as exc:
        parser.exit(2, f"error: {exc}\n")
    return params


@dataclass(frozen=True)
class Stage:
    """One run of a stage: its typed params by section (its own and the shared ones) and its one-line failure."""

    name: str
    params: dict

    @property
    def section(self) -> Any:
        """The stage's own params section."""
        return self.params[self.name]

    def settings(self, cls: type[T], section: str | None = None, **extra: Any) -> T:
        """cls filled by name from the stage's own params section (or the named one), then from extra."""
        return pick(cls, self.params[section or self.name], **extra)

    @contextmanager
    def failing(self, *errors: type[BaseException]) -> Iterator[None]:
        """Inside, any of errors ends the stage with its one-line failure (see failure)."""
        try:
            yield
        except errors as exc:
            raise failure(self.name, exc) from None


def open_stage(name: str, doc: str, argv: list[str] | None, shared: tuple[str, ...] = (),
               choices: Mapping[str, Sequence[str]] | None = None) -> Stage:
    """The stage's run from its command line (stage_params: overrides, --help, status 2 on a bad value)."""
    return Stage(name, stage_params(name, doc, argv, shared, choices))


def _compute(overrides: list[str]) -> executor.Compute:
    """The `compute` block (backend, Ray address, GPUs per task); a params.yaml without it runs locally."""
    try:
        values = load_sections(("compute",), overrides)["compute"]
    except ParamsError:
        return executor.Compute()
    return typed(executor.Compute, values, "compute")


def failure(stage: str, exc: BaseException) -> SystemExit:
    """The one-line exit of stage after exc; a missing input names the stage that makes it."""
    if isinstance(exc, FileNotFoundError) and exc.filename:
        maker = producer_of(exc.filename)
        how = f": make it with `dvc repro {maker}`" if maker else ""
        return SystemExit(f"{stage} failed: {exc.filename} does not exist{how}")
    return SystemExit(f"{stage} failed: {exc}")


def run(main: Callable[[], None], stage: str) -> None:
    """A stage's main, then the line that closes its log: its wall time."""
    start = time.monotonic()
    main()
    logging.getLogger(f"grasplat.{stage}").info("%s finished in %s", stage, clock(time.monotonic() - start))
