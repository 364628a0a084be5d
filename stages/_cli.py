"""Shared command-line handling for the stage modules."""

from __future__ import annotations

import argparse
import logging
import os

from pipeline.hand import HandAsset, load_hand
from pipeline.params import ParamsError, load_sections


def stage_params(name: str, doc: str, argv: list[str] | None, shared: tuple[str, ...] = ()) -> dict:
    """Parse `key=value` overrides for stage name; returns its params section (and shared ones) by name."""
    parser = argparse.ArgumentParser(prog=f"python -m stages.{name}", description=doc,
                                     epilog=f"Overrides use params.yaml's dotted keys, e.g. {name}.<key>=<value>.")
    parser.add_argument("overrides", nargs="*", metavar="key=value")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        return load_sections((name, *shared), args.overrides)
    except ParamsError as exc:
        parser.exit(2, f"error: {exc}\n")


def hand_from_params(hand: dict) -> HandAsset:
    """The hand model the shared 'hand' params group names (the open hand when empty)."""
    return load_hand(hand["model"] or None, cache=bool(hand["cache_npz"]))


def backbone_files(train: dict) -> tuple[str | None, str | None]:
    """The DINOv2 checkpoint and DVT denoiser of the train section, or $GRASPLAT_DINOV2 / $GRASPLAT_DVT."""
    dinov2 = train["dinov2_checkpoint"] or os.environ.get("GRASPLAT_DINOV2", "")
    dvt = train["dvt_checkpoint"] or os.environ.get("GRASPLAT_DVT", "")
    return dinov2 or None, dvt or None
