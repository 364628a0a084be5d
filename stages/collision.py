"""Split every object into convex collision parts for MuJoCo (CoACD, or the hull when nearly convex)."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import failure, run, stage_params
from pipeline.core.settings import pick
from pipeline.sim.collision import CACHE_FOLDER, DecompositionSettings
from pipeline.steps.collision import decompose_objects, own_names

log = logging.getLogger("grasplat.collision")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("collision", __doc__, argv, shared=("synthesize",))
    section = params["collision"]
    try:
        objects = tables.read_table(section.tables_dir / "objects.parquet")
    except FileNotFoundError as exc:
        raise failure("collision", exc) from None
    cache = params["synthesize"].report_dir / CACHE_FOLDER  # the synthesiser's check's decompositions
    try:
        names = own_names(section.out_dir, objects.column("object_id").to_pylist())
        with atomic.output_set(section.out_dir, names) as out:
            collision, rejects = decompose_objects(objects, pick(DecompositionSettings, section), out, Path.cwd(),
                                                   workers=section.workers, cache=cache if cache.is_dir() else None,
                                                   final_dir=section.out_dir)
            tables.write_table(collision, out / "collision.parquet")
            tables.write_table(rejects, out / "rejects.parquet")
    except ValueError as exc:
        raise failure("collision", exc) from None
    methods = collision.column("method").to_pylist()
    log.info("collision: %d objects (%s), %d rejects -> %s", collision.num_rows,
             ", ".join(f"{m} {methods.count(m)}" for m in ("hull", "coacd", "hull_fallback")), rejects.num_rows,
             section.out_dir)


if __name__ == "__main__":
    run(main, "collision")
