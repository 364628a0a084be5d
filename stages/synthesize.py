"""Build the embedded default: textured objects (or your meshes) and grasp sequences, in the GraspXL layout."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline import tables
from pipeline.grasp.dataset import synthesize_dataset
from pipeline.grasp.optimize import GraspModel, GraspSettings
from pipeline.grasp.synthesize import SynthSettings
from pipeline.sim.collision import CACHE_FOLDER
from pipeline.sim.validation import TrialCheck
from pipeline.hand import HandAssetError
from pipeline.ingest.dataset import Rejects
from pipeline.objects.catalog import clear_generated, write_catalog, write_marker
from pipeline.objects.importer import import_meshes
from stages._cli import hand_from_params, stage_params

log = logging.getLogger("grasplat.synthesize")


def main(argv: list[str] | None = None) -> None:
    params = stage_params("synthesize", __doc__, argv, shared=("hand",))
    p, hand_p = params["synthesize"], params["hand"]
    out, report = Path(p["out_dir"]), Path(p["report_dir"])
    rejects = Rejects("synthesize")
    try:
        hand = hand_from_params(hand_p)
        if p["mesh_root"]:
            clear_generated(out)
            import_meshes(Path(p["mesh_root"]), p["mesh_units"], out, Path.cwd(), rejects)
        else:
            write_catalog(out, p["num_objects"], p["seed"], p["texture_size"])
    except (FileExistsError, FileNotFoundError, ValueError, HandAssetError) as exc:
        raise SystemExit(f"synthesize failed: {exc}") from None
    settings = SynthSettings(attempts=p["attempts"], retries=p["retries"], grasp=GraspSettings(steps=p["steps"]))
    check = p["simulated_check"]
    if check not in ("none", "contact", "hold"):
        raise SystemExit(f"synthesize failed: simulated_check is none, contact or hold, not {check!r}")
    validator = TrialCheck(hand, rule=check, cache=report / CACHE_FOLDER) if check != "none" else None
    tries = synthesize_dataset(out, GraspModel(hand), settings, Path.cwd(), rejects, report / "contact_sheets",
                               validator=validator, workers=int(p["workers"]))
    write_marker(out, {"generator": "grasplat synthesize", "mesh_root": str(p["mesh_root"]), "seed": p["seed"],
                       "hand_model": hand.name, "hand_model_sha256": hand.checksum()})
    tables.write_table(tries, report / "grasp_tries.parquet")
    tables.write_table(rejects.table(), report / "rejects.parquet")
    passed = sum(tries.column("passed").to_pylist())
    firsts = [ok for ok, i in zip(tries.column("passed").to_pylist(), tries.column("try_index").to_pylist()) if i == 0]
    log.info("synthesize: %d passing grasps from %d tries (%.0f%% of first tries pass), %d rejects -> %s",
             passed, tries.num_rows, 100 * sum(firsts) / max(1, len(firsts)), len(rejects.rows), out)


if __name__ == "__main__":
    main()
