"""Shared command-line handling for the stage modules."""

from __future__ import annotations

import argparse
import logging
import os

from pipeline import executor
from pipeline import shards as shards_lib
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
        params = load_sections((name, *shared), args.overrides)
        executor.configure(_compute(args.overrides))
    except (ParamsError, ValueError) as exc:
        parser.exit(2, f"error: {exc}\n")
    return params


def _compute(overrides: list[str]) -> executor.Compute:
    """The `compute` block (backend, Ray address, GPUs per task); a params.yaml without it runs locally."""
    try:
        c = load_sections(("compute",), overrides)["compute"]
    except ParamsError:
        return executor.Compute()
    return executor.Compute(backend=str(c.get("backend", "local")), ray_address=str(c.get("ray_address") or ""),
                            gpus_per_task=float(c.get("gpus_per_task") or 0))


def shard_objects(objects: list[str], only: list, shard: int, shards: dict) -> list[str] | None:
    """The object ids a per-object stage works on: those of its shard (shards: the `shards` section), within
    only when given; None (every object) for the single shard with no only."""
    try:
        ids = shards_lib.objects_of([o for o in objects if not only or o in only], int(shard), int(shards["count"]))
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    return None if int(shards["count"]) == 1 and not only else ids


def hand_from_params(hand: dict) -> HandAsset:
    """The hand model the shared 'hand' params group names (the open hand when empty)."""
    return load_hand(hand["model"] or None, cache=bool(hand["cache_npz"]))


def backbone_files(train: dict) -> tuple[str | None, str | None]:
    """The DINOv2 checkpoint and DVT denoiser of the train section, or $GRASPLAT_DINOV2 / $GRASPLAT_DVT."""
    dinov2 = train["dinov2_checkpoint"] or os.environ.get("GRASPLAT_DINOV2", "")
    dvt = train["dvt_checkpoint"] or os.environ.get("GRASPLAT_DVT", "")
    return dinov2 or None, dvt or None
