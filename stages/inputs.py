"""Fingerprint the real inputs that params or environment variables name, so DVC reruns what a changed one feeds."""

from __future__ import annotations

import json
import logging

from pipeline.core import atomic
from pipeline.core.cli import open_stage, run
from pipeline.steps.inputs import input_manifest, summary

log = logging.getLogger("grasplat.inputs")


def main(argv: list[str] | None = None) -> None:
    params = open_stage("inputs", __doc__, argv, shared=("hand", "ingest", "synthesize")).params
    ingest, synth = params["ingest"], params["synthesize"]
    named = {"ingest.graspxl_root": ingest.graspxl_root, "ingest.ycb_root": ingest.ycb_root,
             "hand.model": params["hand"].model, "synthesize.mesh_root": synth.mesh_root}
    manifest = input_manifest(named, tracked={synth.out_dir})
    out = params["inputs"].out_file
    atomic.write_text(out, json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    log.info("inputs: %s -> %s", summary(manifest), out)


if __name__ == "__main__":
    run(main, "inputs")
