"""Split every object into convex collision parts for MuJoCo (CoACD, or the hull when nearly convex)."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.core import atomic, tables
from pipeline.core.cli import open_stage, run
from pipeline.sim.collision import CACHE_FOLDER, DecompositionSettings
from pipeline.steps.collision import decompose_objects, own_names

log = logging.getLogger("grasplat.collision")


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("collision", __doc__, argv, shared=("synthesize",))
    section = stage.section
    with stage.failing(FileNotFoundError):
        objects = tables.read_table(section.tables_dir / "objects.parquet")
    cache = stage.params["synthesize"].report_dir / CACHE_FOLDER  # the synthesiser's check's decompositions
    with stage.failing(ValueError):
        names = own_names(section.out_dir, objects.column("object_id").to_pylist())
        with atomic.output_set(section.out_dir, names) as out:
            collision, rejects = decompose_objects(objects, stage.settings(DecompositionSettings), out, Path.cwd(),
                                                   workers=section.workers, cache=cache if cache.is_dir() else None,
                                                   final_dir=section.out_dir)
            tables.write_table(collision, out / "collision.parquet")
            tables.write_table(rejects, out / "rejects.parquet")
    methods = collision.column("method").to_pylist()
    log.info("collision: %d objects (%s), %d rejects -> %s", collision.num_rows,
             ", ".join(f"{m} {methods.count(m)}" for m in ("hull", "coacd", "hull_fallback")), rejects.num_rows,
             section.out_dir)


if __name__ == "__main__":
    run(main, "collision")
