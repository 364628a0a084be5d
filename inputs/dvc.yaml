# The real inputs' fingerprints, the stage every `dvc repro` reruns (its inputs lie outside DVC's view). It has a
# dvc.yaml of its own so that its rerun rewrites only its own small dvc.lock: DVC rewrites a stage's lock file after
# each run, and the pipeline's, which holds every stage's hashes, takes about 0.8 s to rewrite (1.6 s of a no-op).
vars:
  - ../params.yaml:inputs
stages:
  inputs:
    wdir: ..  # run from the repository root, like dvc.yaml's stages
    cmd: python -m stages.inputs
    always_changed: true  # the files it fingerprints lie outside DVC's view; an unchanged fingerprint reruns nothing
    deps:
      - stages/__init__.py
      - stages/inputs.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/settings.py
      - pipeline/steps/__init__.py
      - pipeline/steps/inputs.py
    params:
      - inputs
      - hand.model
      - ingest.graspxl_root
      - ingest.ycb_root
      - synthesize.mesh_root
      - synthesize.out_dir
    outs:
      - ${inputs.out_file}
