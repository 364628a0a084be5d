"""The command line every stage module shares: `python -m stages.<name> [key=value ...]`."""

from __future__ import annotations

import argparse
import logging

from pipeline.core import executor
from pipeline.core.params import ParamsError, load_sections, load_settings
from pipeline.core.settings import typed


def stage_params(name: str, doc: str, argv: list[str] | None, shared: tuple[str, ...] = ()) -> dict:
    """Parse `key=value` overrides for stage name; returns its typed params section (and the shared ones) by name,
    or exits with status 2 and one line naming the bad key or value."""
    parser = argparse.ArgumentParser(prog=f"python -m stages.{name}", description=doc,
                                     epilog=f"Overrides use params.yaml's dotted keys, e.g. {name}.<key>=<value>.")
    parser.add_argument("overrides", nargs="*", metavar="key=value")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        params = load_settings((name, *shared), args.overrides)
        executor.configure(_compute(args.overrides))
    except ValueError as exc:
        parser.exit(2, f"error: {exc}\n")
    return params


def _compute(overrides: list[str]) -> executor.Compute:
    """The `compute` block (backend, Ray address, GPUs per task); a params.yaml without it runs locally."""
    try:
        values = load_sections(("compute",), overrides)["compute"]
    except ParamsError:
        return executor.Compute()
    return typed(executor.Compute, values, "compute")
