"""The collision stage's work: every object split into convex collision parts for MuJoCo (CoACD, or the hull
when nearly convex), fanned out over the executor, with the collision and rejects tables."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa

from pipeline.core import meshes, tables
from pipeline.core.executor import map_ordered
from pipeline.core.rejects import Rejects, display_path
from pipeline.sim.collision import DecompositionSettings, decompose, volume_ratio, write_parts


def _decompose_task(job: tuple) -> tuple[dict | None, tuple | None]:
    obj, s, out, base, cache, final = job
    try:
        mesh = meshes.load_object_mesh(obj, base)
        d = decompose(mesh, s, cache, store=False)
    except Exception as exc:  # the per-object boundary: a bad mesh, a failing decomposition
        reason = f"cannot decompose: {exc}".splitlines()[0]
        return None, ("object", obj["object_id"], display_path(base / obj["mesh_path"], base), reason)
    paths = write_parts(out / obj["object_id"], d.parts)
    return {"object_id": obj["object_id"], "method": d.method, "parts": len(d.parts),
            "part_paths": [display_path(final / obj["object_id"] / p.name, base) for p in paths],
            "volume_ratio": volume_ratio(d.parts, mesh),
            "note": d.note}, None


def decompose_objects(objects: pa.Table, s: DecompositionSettings, out: Path, base: Path, workers: int = 1,
                      cache: Path | None = None, final_dir: Path | None = None) -> tuple[pa.Table, pa.Table]:
    """The collision and rejects tables of every object (parts in out/<object_id>/, named in the table under
    final_dir, out when None: what out becomes once the stage's set is complete; a mesh that cannot be loaded is a
    reject); cache: where earlier decompositions are looked up (read only)."""
    jobs = [(o, s, out, base, cache, final_dir or out) for o in objects.to_pylist()]
    results = map_ordered(_decompose_task, jobs, workers, desc="collision")
    rejects = Rejects("collision")
    for _, problem in results:
        if problem:
            rejects.add(*problem)
    rows = [row for row, _ in results if row]
    return tables.build_table(tables.COLLISION, tables.rows_to_columns(tables.COLLISION, rows)), rejects.table()


def own_names(out_dir: Path, object_ids: list[str]) -> set[str]:
    """What the stage's folder may hold: its tables, its objects' part folders, and earlier runs' folders that
    hold collision parts only."""
    earlier = {d.name for d in Path(out_dir).iterdir() if d.is_dir()
               and all(f.name.startswith("part_") and f.suffix == ".obj" for f in d.iterdir())} \
        if Path(out_dir).is_dir() else set()
    return {"collision.parquet", "rejects.parquet", *object_ids, *earlier}
