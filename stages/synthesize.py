"""Generate the embedded default: textured objects in the GraspXL release layout."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.objects.catalog import write_catalog
from stages._cli import stage_params

log = logging.getLogger("grasplat.synthesize")


def main(argv: list[str] | None = None) -> None:
    p = stage_params("synthesize", __doc__, argv)
    paths = write_catalog(Path(p["out_dir"]), p["num_objects"], p["seed"], p["texture_size"])
    log.info("wrote %d objects under %s", len(paths), p["out_dir"])


if __name__ == "__main__":
    main()
