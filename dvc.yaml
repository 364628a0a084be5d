# grasplat pipeline. `dvc repro` runs it all; `python -m stages.<name>` runs one stage. Its first stage, `inputs`,
# is in inputs/dvc.yaml (DVC runs it first, as every stage here depends on its output).
# A stage whose section has `workers` lists that section's other keys one by one: how many processes run the work
# does not change what they write, so changing it reruns nothing (tests/test_dvc_yaml.py checks the lists).
# Code deps list each pipeline/core module a stage imports, so an edit there reruns only those stages; other
# packages are listed whole or file by file, as the stage imports them (tests/test_dvc_yaml.py names what is missing).
stages:
  synthesize:
    cmd: python -m stages.synthesize
    deps:
      - ${inputs.out_file}
      - stages/__init__.py
      - stages/synthesize.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/camera.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/meshes.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/preview.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/rejects.py
      - pipeline/core/rotations.py
      - pipeline/core/safe_pickle.py
      - pipeline/core/settings.py
      - pipeline/core/tables.py
      - pipeline/steps/__init__.py
      - pipeline/steps/synthesize.py
      - pipeline/grasp
      - pipeline/hand
      - pipeline/ingest/__init__.py
      - pipeline/ingest/graspxl.py
      - pipeline/ingest/inputs.py
      - pipeline/ingest/ycb.py
      - pipeline/objects
      - pipeline/render/__init__.py
      - pipeline/render/skin.py
      - pipeline/sim
    params:
      - hand
      - synthesize.out_dir
      - synthesize.report_dir
      - synthesize.num_objects
      - synthesize.families
      - synthesize.seed
      - synthesize.texture_size
      - synthesize.mesh_root
      - synthesize.mesh_units
      - synthesize.attempts
      - synthesize.retries
      - synthesize.min_grasps
      - synthesize.steps
      - synthesize.simulated_check
    outs:
      - ${synthesize.out_dir}
      - ${synthesize.report_dir}
  ingest:
    cmd: python -m stages.ingest
    deps:
      - ${inputs.out_file}
      - stages/__init__.py
      - stages/ingest.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/camera.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/meshes.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/rejects.py
      - pipeline/core/rotations.py
      - pipeline/core/safe_pickle.py
      - pipeline/core/settings.py
      - pipeline/core/tables.py
      - pipeline/steps/__init__.py
      - pipeline/steps/ingest.py
      - pipeline/grasp/__init__.py
      - pipeline/grasp/surface.py
      - pipeline/hand
      - pipeline/ingest
      - ${synthesize.out_dir}
    params:
      - hand
      - ingest
    outs:
      - ${ingest.out_dir}
  render:
    foreach: ${shards.ids}  # a handful of shards, never one stage per object
    do:
      cmd: python -m stages.render render.shard=${item} render.out_dir=${shards.dir}/render/shard-${item}
      deps:
        - ${inputs.out_file}
        - stages/__init__.py
        - stages/render.py
        - pipeline/__init__.py
        - pipeline/core/__init__.py
        - pipeline/core/atomic.py
        - pipeline/core/camera.py
        - pipeline/core/cli.py
        - pipeline/core/config.py
        - pipeline/core/executor.py
        - pipeline/core/ids.py
        - pipeline/core/meshes.py
        - pipeline/core/params.py
        - pipeline/core/params_help.py
        - pipeline/core/preview.py
        - pipeline/core/producers.py
        - pipeline/core/progress.py
        - pipeline/core/rejects.py
        - pipeline/core/rotations.py
        - pipeline/core/safe_pickle.py
        - pipeline/core/settings.py
        - pipeline/core/shards.py
        - pipeline/core/tables.py
        - pipeline/core/views.py
        - pipeline/steps/__init__.py
        - pipeline/steps/render.py
        - pipeline/hand
        - pipeline/render
        - ${ingest.out_dir}
        - ${synthesize.out_dir}
      params:
        - hand
        - render.tables_dir
        - render.out_dir
        - render.size
        - render.fov_deg
        - render.supersample
        - render.object_views
        - render.heldout_every
        - render.grasp_views
        - render.input_views
        - render.hand_poses
        - render.hand_views
        - render.only
        - render.shard
        - shards.ids
      outs:
        - ${shards.dir}/render/shard-${item}
  render_merge:
    cmd: python -m stages.shards render
    deps:
      - stages/__init__.py
      - stages/shards.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/settings.py
      - pipeline/core/shards.py
      - pipeline/core/tables.py
      - pipeline/steps/__init__.py
      - pipeline/steps/shards.py
      - ${shards.dir}/render
    params:
      - shards
    outs:
      - ${render.out_dir}
  fit_objects:
    foreach: ${shards.ids}
    do:
      cmd: python -m stages.fit_objects fit_objects.shard=${item} fit_objects.out_dir=${shards.dir}/fit_objects/shard-${item}
      deps:
        - stages/__init__.py
        - stages/fit_objects.py
        - pipeline/__init__.py
        - pipeline/core/__init__.py
        - pipeline/core/atomic.py
        - pipeline/core/camera.py
        - pipeline/core/cli.py
        - pipeline/core/config.py
        - pipeline/core/executor.py
        - pipeline/core/ids.py
        - pipeline/core/meshes.py
        - pipeline/core/params.py
        - pipeline/core/params_help.py
        - pipeline/core/preview.py
        - pipeline/core/producers.py
        - pipeline/core/progress.py
        - pipeline/core/rejects.py
        - pipeline/core/rotations.py
        - pipeline/core/sets.py
        - pipeline/core/settings.py
        - pipeline/core/shards.py
        - pipeline/core/tables.py
        - pipeline/core/views.py
        - pipeline/steps/__init__.py
        - pipeline/steps/fit_objects.py
        - pipeline/splat
        - ${ingest.out_dir}
        - ${render.out_dir}
        - ${shards.dir}/render
      params:
        - fit_objects.tables_dir
        - fit_objects.renders_dir
        - fit_objects.out_dir
        - fit_objects.gaussians
        - fit_objects.sh_degree
        - fit_objects.iterations
        - fit_objects.backend
        - fit_objects.seed
        - fit_objects.only
        - fit_objects.splits
        - fit_objects.shard
        - shards.ids
        - train.zeroshot_family
      outs:
        - ${shards.dir}/fit_objects/shard-${item}
  fit_objects_merge:
    cmd: python -m stages.shards fit_objects
    deps:
      - stages/__init__.py
      - stages/shards.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/settings.py
      - pipeline/core/shards.py
      - pipeline/core/tables.py
      - pipeline/steps/__init__.py
      - pipeline/steps/shards.py
      - ${shards.dir}/fit_objects
    params:
      - shards
    outs:
      - ${fit_objects.out_dir}
  fit_hand:
    cmd: python -m stages.fit_hand
    deps:
      - ${inputs.out_file}
      - stages/__init__.py
      - stages/fit_hand.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/camera.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/preview.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/rotations.py
      - pipeline/core/safe_pickle.py
      - pipeline/core/settings.py
      - pipeline/core/tables.py
      - pipeline/core/views.py
      - pipeline/steps/__init__.py
      - pipeline/steps/fit_hand.py
      - pipeline/hand
      - pipeline/handsplat
      - pipeline/splat
      - ${ingest.out_dir}
      - ${render.out_dir}
      - ${fit_objects.out_dir}
      - ${shards.dir}
    params:
      - hand
      - fit_hand
    outs:
      - ${fit_hand.out_dir}
  collision:
    cmd: python -m stages.collision
    deps:
      - stages/__init__.py
      - stages/collision.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/meshes.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/rejects.py
      - pipeline/core/settings.py
      - pipeline/core/tables.py
      - pipeline/steps/__init__.py
      - pipeline/steps/collision.py
      - pipeline/sim/__init__.py
      - pipeline/sim/collision.py
      - ${ingest.out_dir}
      - ${synthesize.report_dir}
    params:
      - collision.tables_dir
      - collision.out_dir
      - collision.convex_ratio
      - collision.threshold
      - collision.max_parts
      - collision.seed
    outs:
      - ${collision.out_dir}
  train:
    foreach: ${variants}  # the paper's Table I variants (params.yaml), at the embedded default's size
    do:
      cmd: python -m stages.train train.variant=${key}
      deps:
        - ${inputs.out_file}
        - stages/__init__.py
        - stages/train.py
        - pipeline/__init__.py
        - pipeline/core/__init__.py
        - pipeline/core/atomic.py
        - pipeline/core/camera.py
        - pipeline/core/cli.py
        - pipeline/core/config.py
        - pipeline/core/executor.py
        - pipeline/core/ids.py
        - pipeline/core/params.py
        - pipeline/core/params_help.py
        - pipeline/core/producers.py
        - pipeline/core/progress.py
        - pipeline/core/rotations.py
        - pipeline/core/safe_pickle.py
        - pipeline/core/sets.py
        - pipeline/core/settings.py
        - pipeline/core/tables.py
        - pipeline/core/views.py
        - pipeline/steps/__init__.py
        - pipeline/steps/train.py
        - pipeline/hand
        - pipeline/handsplat
        - pipeline/model
        - pipeline/splat
        - ${ingest.out_dir}
        - ${render.out_dir}
        - ${fit_objects.out_dir}
        - ${shards.dir}
        - ${fit_hand.out_dir}
      params:
        - hand
        - train
        - variants.${key}
      outs:
        - ${train.models_dir}/${key}
        - ${train.live_dir}/${key}/metrics.json:  # the last training step's values: not a comparison
            cache: false
      plots:
        - ${train.live_dir}/${key}/plots/metrics:
            cache: false
            x: step
  evaluate:
    foreach: ${variants}
    do:
      cmd: python -m stages.evaluate evaluate.variant=${key}
      deps:
        - ${inputs.out_file}
        - stages/__init__.py
        - stages/evaluate.py
        - pipeline/__init__.py
        - pipeline/core/__init__.py
        - pipeline/core/atomic.py
        - pipeline/core/camera.py
        - pipeline/core/cli.py
        - pipeline/core/config.py
        - pipeline/core/executor.py
        - pipeline/core/ids.py
        - pipeline/core/params.py
        - pipeline/core/params_help.py
        - pipeline/core/producers.py
        - pipeline/core/progress.py
        - pipeline/core/rotations.py
        - pipeline/core/safe_pickle.py
        - pipeline/core/sets.py
        - pipeline/core/settings.py
        - pipeline/core/tables.py
        - pipeline/core/views.py
        - pipeline/steps/__init__.py
        - pipeline/steps/evaluate.py
        - pipeline/hand
        - pipeline/handsplat
        - pipeline/model
        - pipeline/splat
        - ${ingest.out_dir}
        - ${render.out_dir}
        - ${shards.dir}/render
        - ${train.models_dir}/${key}
      params:
        - hand
        - train
        - evaluate
      outs:
        - ${evaluate.predictions_dir}/${key}.parquet
        - ${evaluate.metrics_dir}/${key}.json:  # every split, seed and family: read it, or metrics/table
            cache: false
  simulate:
    cmd: python -m stages.simulate
    deps:
      - ${inputs.out_file}
      - stages/__init__.py
      - stages/simulate.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/meshes.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/rotations.py
      - pipeline/core/safe_pickle.py
      - pipeline/core/settings.py
      - pipeline/core/stats.py
      - pipeline/core/tables.py
      - pipeline/steps/__init__.py
      - pipeline/steps/simulate.py
      - pipeline/grasp/__init__.py
      - pipeline/grasp/surface.py
      - pipeline/hand
      - pipeline/sim
      - ${ingest.out_dir}
      - ${render.out_dir}
      - ${collision.out_dir}
      - ${evaluate.predictions_dir}
    params:
      - hand
      - simulate.tables_dir
      - simulate.renders_dir
      - simulate.predictions_dir
      - simulate.collision_dir
      - simulate.out_dir
      - simulate.metrics_file
      - simulate.baselines_from
      - simulate.variants
      - simulate.hands
      - simulate.menagerie_root
      - simulate.save_mjcf
      - simulate.timestep
      - simulate.solver
      - simulate.cone
      - simulate.friction
      - simulate.torsional_friction
      - simulate.condim
      - simulate.impratio
      - simulate.contact_timeconst
      - simulate.density
      - simulate.finger_kp
      - simulate.open_angle
      - simulate.squeeze
      - simulate.hold_time
      - simulate.hold_force_g
      - simulate.max_penetration_m
      - simulate.min_fingers
      - simulate.max_displacement_m
      - simulate.max_rotation_deg
      - variants
    outs:
      - ${simulate.out_dir}
      - ${simulate.metrics_file}:
          cache: false
  compare:
    cmd: python -m stages.compare
    deps:
      - stages/__init__.py
      - stages/compare.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/sets.py
      - pipeline/core/settings.py
      - pipeline/core/stats.py
      - pipeline/core/tables.py
      - pipeline/steps/__init__.py
      - pipeline/steps/compare.py
      - pipeline/model/__init__.py
      - pipeline/model/splits.py
      - ${evaluate.predictions_dir}
      - ${compare.trials_file}
      - ${train.tables_dir}/grasps.parquet
    params:
      - compare
      - variants
      - simulate.baselines_from
      - train.zeroshot_family
    outs:
      - ${compare.out_file}:
          cache: false
    metrics:  # Table I, a row per method: what `dvc metrics show` prints
      - ${compare.rows_dir}:
          cache: false
  report:
    cmd: python -m stages.report
    deps:
      - ${inputs.out_file}
      - stages/__init__.py
      - stages/report.py
      - pipeline/__init__.py
      - pipeline/core/__init__.py
      - pipeline/core/atomic.py
      - pipeline/core/camera.py
      - pipeline/core/cli.py
      - pipeline/core/config.py
      - pipeline/core/executor.py
      - pipeline/core/ids.py
      - pipeline/core/params.py
      - pipeline/core/params_help.py
      - pipeline/core/producers.py
      - pipeline/core/progress.py
      - pipeline/core/rotations.py
      - pipeline/core/safe_pickle.py
      - pipeline/core/sets.py
      - pipeline/core/settings.py
      - pipeline/core/tables.py
      - pipeline/core/views.py
      - pipeline/steps/__init__.py
      - pipeline/steps/report.py
      - pipeline/grasp/__init__.py
      - pipeline/grasp/surface.py
      - pipeline/hand
      - pipeline/handsplat
      - pipeline/report
      - pipeline/sim
      - pipeline/splat
      - ${synthesize.report_dir}
      - ${ingest.out_dir}
      - ${render.out_dir}
      - ${fit_objects.out_dir}
      - ${shards.dir}
      - ${fit_hand.out_dir}
      - ${collision.out_dir}
      - ${evaluate.predictions_dir}
      - ${evaluate.metrics_dir}
      - ${train.live_dir}
      - ${simulate.out_dir}
      - ${report.study_table1}
    params:
      - report
      - variants
    outs:
      - ${report.out_file}
