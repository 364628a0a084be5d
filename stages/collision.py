"""Split every object into convex collision parts for MuJoCo (CoACD, or the hull when nearly convex)."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline import tables
from pipeline.ingest.dataset import Rejects
from pipeline.sim.collision import CACHE_FOLDER, DecompositionSettings, decompose_objects
from stages._cli import stage_params

log = logging.getLogger("grasplat.collision")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("collision", __doc__, argv, shared=("synthesize",))
    p = params["collision"]
    out = Path(p["out_dir"])
    try:
        objects = tables.read_table(Path(p["tables_dir"]) / "objects.parquet")
    except FileNotFoundError as exc:
        raise SystemExit(f"collision failed: missing input {exc} (run the ingest stage first)") from None
    s = DecompositionSettings(convex_ratio=float(p["convex_ratio"]), threshold=float(p["threshold"]),
                              max_parts=int(p["max_parts"]), seed=int(p["seed"]))
    cache = Path(params["synthesize"]["report_dir"]) / CACHE_FOLDER  # the synthesiser's check's decompositions
    rows, problems = decompose_objects(objects.to_pylist(), s, out, Path.cwd(), workers=int(p["workers"]),
                                       cache=cache if cache.is_dir() else None)
    rejects = Rejects("collision")
    for problem in problems:
        rejects.add(*problem)
    tables.write_table(tables.build_table(tables.COLLISION, tables.rows_to_columns(tables.COLLISION, rows)),
                       out / "collision.parquet")
    tables.write_table(rejects.table(), out / "rejects.parquet")
    log.info("collision: %d objects (%s), %d rejects -> %s", len(rows),
             ", ".join(f"{m} {sum(r['method'] == m for r in rows)}" for m in ("hull", "coacd", "hull_fallback")),
             rejects.table().num_rows, out)


if __name__ == "__main__":
    main()
