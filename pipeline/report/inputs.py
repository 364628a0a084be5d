"""Everything the report reads from a run's outputs, as plain rows; what is missing is left empty."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.core import tables
from pipeline.core.sets import sets_of


@dataclass
class RunOutputs:
    """A run's tables (as row dicts), metrics and training curves."""

    objects: list[dict]
    grasps: list[dict]
    views: list[dict]
    splats: list[dict]
    hand_fit: list[dict]
    grasp_check: list[dict]
    collision: list[dict]
    trials: list[dict]
    predictions: dict[str, list[dict]]  # variant -> rows
    metrics: dict[str, dict]  # variant -> the evaluate stage's JSON
    simulate: dict
    curves: dict[str, dict[str, list[tuple[float, float]]]]  # variant -> loss term -> (step, value)
    rejects: dict[str, list[dict]] = field(default_factory=dict)  # stage -> rows
    table1: dict = field(default_factory=dict)  # the compare stage's Table I with intervals


def rows(path: Path) -> list[dict]:
    """The rows of a Parquet table, [] when the file does not exist."""
    return tables.read_table(path).to_pylist() if Path(path).is_file() else []


def curves(live_dir: Path) -> dict[str, list[tuple[float, float]]]:
    """Every DVCLive TSV under live_dir/plots/metrics: its name there (seed-0/train/total) -> (step, value)."""
    root, out = Path(live_dir) / "plots" / "metrics", {}
    for tsv in sorted(root.rglob("*.tsv")):
        with tsv.open(newline="") as fh:
            reader = csv.DictReader(fh, delimiter="\t")
            out[tsv.relative_to(root).with_suffix("").as_posix()] = [(float(r["step"]), float(r[tsv.stem]))
                                                                     for r in reader]
    return out


def _json(path: Path) -> dict:
    return json.loads(Path(path).read_text()) if Path(path).is_file() else {}


def training_sets(items: list[dict], zeroshot_family: str, has_ycb: bool) -> list[dict]:
    """Objects' or grasps' rows with split replaced by the set training put them in (the held-out family's
    objects, split train in the tables, are zeroshot there), so the report counts what training used."""
    sets = sets_of([r["split"] for r in items], [r["object_id"] for r in items], zeroshot_family, has_ycb)
    return [{**r, "split": s} for r, s in zip(items, sets, strict=True)]


def load_run(dirs: dict[str, Path], variants: list[str], metrics_dir: Path, simulate_file: Path,
             live_dir: Path, table1_file: Path | None = None, zeroshot_family: str = "") -> RunOutputs:
    """Read a run whose stage folders are dirs (tables, synth, renders, splats, hand, collision, predictions,
    trials), objects and grasps in their training sets (training_sets)."""
    rejects = {name: rows(dirs[key] / "rejects.parquet") for name, key in
               (("synthesize", "synth"), ("ingest", "tables"), ("render", "renders"), ("fit_objects", "splats"),
                ("collision", "collision"))}
    objects, grasps = rows(dirs["tables"] / "objects.parquet"), rows(dirs["tables"] / "grasps.parquet")
    has_ycb = any(o["split"] == "zeroshot" for o in objects)
    return RunOutputs(
        objects=training_sets(objects, zeroshot_family, has_ycb),
        grasps=training_sets(grasps, zeroshot_family, has_ycb),
        views=rows(dirs["renders"] / "views.parquet"), splats=rows(dirs["splats"] / "splats.parquet"),
        hand_fit=rows(dirs["hand"] / "hand_fit.parquet"), grasp_check=rows(dirs["hand"] / "grasp_check.parquet"),
        collision=rows(dirs["collision"] / "collision.parquet"), trials=rows(dirs["trials"] / "trials.parquet"),
        predictions={v: rows(dirs["predictions"] / f"{v}.parquet") for v in variants},
        metrics={v: m for v in variants if (m := _json(Path(metrics_dir) / f"{v}.json"))},
        simulate=_json(simulate_file), curves={v: curves(Path(live_dir) / v) for v in variants}, rejects=rejects,
        table1=_json(table1_file) if table1_file else {})
