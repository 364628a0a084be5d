"""Read GraspXL- and YCB-layout inputs into the objects, sequences, grasps and rejects tables."""

from __future__ import annotations

import logging
from collections import Counter
from pathlib import Path

from pipeline import tables
from pipeline.hand import HandAssetError
from pipeline.ingest.dataset import ingest
from stages._cli import hand_from_params, stage_params

log = logging.getLogger("grasplat.ingest")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("ingest", __doc__, argv, shared=("hand",))
    p, hand_p = params["ingest"], params["hand"]
    try:
        hand = hand_from_params(hand_p)
        result = ingest(Path(p["graspxl_root"]) if p["graspxl_root"] else None, p["graspxl_convention"],
                        Path(p["ycb_root"]) if p["ycb_root"] else None, p["ycb_units"], hand,
                        float(p["lift_threshold_m"]), float(p["test_fraction"]), Path.cwd())
    except (FileNotFoundError, ValueError, HandAssetError) as exc:
        raise SystemExit(f"ingest failed: {exc}") from None
    out = Path(p["out_dir"])
    for name in ("objects", "sequences", "grasps", "rejects"):
        tables.write_table(getattr(result, name), out / f"{name}.parquet")
    reasons = Counter(result.rejects.column("kind").to_pylist())
    log.info("ingest: %d objects, %d sequences (%d frames), %d grasps, %d rejects %s -> %s",
             result.objects.num_rows, len(set(result.sequences.column("sequence_id").to_pylist())),
             result.sequences.num_rows, result.grasps.num_rows, result.rejects.num_rows, dict(reasons) or "", out)


if __name__ == "__main__":
    main()
