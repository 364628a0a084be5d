"""Build the embedded default: textured objects (or your meshes) and grasp sequences, in the GraspXL layout."""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.core import tables
from pipeline.core.cli import open_stage, run
from pipeline.core.rejects import Rejects
from pipeline.grasp.optimize import GraspModel, GraspSettings
from pipeline.grasp.synthesize import SynthSettings
from pipeline.hand import load_hand
from pipeline.objects.catalog import clear_generated, write_catalog, write_marker
from pipeline.objects.importer import import_meshes
from pipeline.sim.collision import CACHE_FOLDER
from pipeline.sim.validation import TrialCheck
from pipeline.steps.synthesize import synthesize_dataset

log = logging.getLogger("grasplat.synthesize")


def main(argv: list[str] | None = None) -> None:
    stage = open_stage("synthesize", __doc__, argv, shared=("hand",))
    synth, hand_params = stage.section, stage.params["hand"]
    rejects = Rejects("synthesize")
    with stage.failing(FileExistsError, FileNotFoundError, ValueError):
        hand = load_hand(hand_params.model, cache=hand_params.cache_npz)
        if synth.mesh_root:
            clear_generated(synth.out_dir)
            import_meshes(Path(synth.mesh_root), synth.mesh_units, synth.out_dir, Path.cwd(), rejects)
        else:
            write_catalog(synth.out_dir, synth.num_objects, synth.seed, synth.texture_size,
                          families=tuple(synth.families))
    settings = stage.settings(SynthSettings, grasp=stage.settings(GraspSettings))
    check = synth.simulated_check
    validator = TrialCheck(hand, rule=check, cache=synth.report_dir / CACHE_FOLDER) if check != "none" else None
    tries = synthesize_dataset(synth.out_dir, GraspModel(hand), settings, Path.cwd(), rejects,
                               synth.report_dir / "contact_sheets", validator=validator, workers=synth.workers)
    write_marker(synth.out_dir, {"generator": "grasplat synthesize", "mesh_root": synth.mesh_root, "seed": synth.seed,
                                 "hand_model": hand.name, "hand_model_sha256": hand.checksum()})
    tables.write_table(tries, synth.report_dir / "grasp_tries.parquet")
    tables.write_table(rejects.table(), synth.report_dir / "rejects.parquet")
    passed = sum(tries.column("passed").to_pylist())
    firsts = [ok for ok, i in zip(tries.column("passed").to_pylist(), tries.column("try_index").to_pylist(),
                                  strict=True) if i == 0]
    log.info("synthesize: %d passing grasps from %d tries (%.0f%% of first tries pass), %d rejects -> %s",
             passed, tries.num_rows, 100 * sum(firsts) / max(1, len(firsts)), len(rejects.rows), synth.out_dir)


if __name__ == "__main__":
    run(main, "synthesize")
