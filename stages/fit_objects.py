"""Fit a 3D Gaussian Splatting model to each object's rendered views; write PLYs and the splats table."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

from pipeline import tables
from pipeline.splat.objects import ObjectFitSettings, fit_objects
from stages._cli import shard_objects, stage_params

log = logging.getLogger("grasplat.fit_objects")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("fit_objects", __doc__, argv, shared=("shards",))
    p = params["fit_objects"]
    out = Path(p["out_dir"])
    try:
        objects = tables.read_table(Path(p["tables_dir"]) / "objects.parquet")
        views = tables.read_table(Path(p["renders_dir"]) / "views.parquet")
    except FileNotFoundError as exc:
        raise SystemExit(f"fit_objects failed: missing input {exc} (run the ingest and render stages first)") from None
    base = ObjectFitSettings()
    fit = dataclasses.replace(base.fit, iterations=int(p["iterations"]), backend=p["backend"], seed=int(p["seed"]))
    settings = dataclasses.replace(base, count=int(p["gaussians"]), sh_degree=int(p["sh_degree"]), fit=fit)
    only = shard_objects(objects.column("object_id").to_pylist(), list(p["only"]), p["shard"], params["shards"])
    splats, rejects = fit_objects(objects, views, settings, out, Path.cwd(), only=only, workers=int(p["workers"]))
    tables.write_table(splats, out / "splats.parquet")
    tables.write_table(rejects, out / "rejects.parquet")
    psnr = splats.column("psnr").to_pylist()
    log.info("fit_objects: %d objects fitted (held-out PSNR %s), %d rejects -> %s", splats.num_rows,
             f"{min(psnr):.2f}-{max(psnr):.2f} dB" if psnr else "n/a", rejects.num_rows, out)


if __name__ == "__main__":
    main()
