# grasplat pipeline. `dvc repro` runs it all; `python -m stages.<name>` runs one stage.
stages:
  synthesize:
    cmd: python -m stages.synthesize
    deps:
      - stages/__init__.py
      - stages/_cli.py
      - stages/synthesize.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/camera.py
      - pipeline/executor.py
      - pipeline/grasp
      - pipeline/hand
      - pipeline/ids.py
      - pipeline/ingest
      - pipeline/model/__init__.py
      - pipeline/model/data.py
      - pipeline/objects
      - pipeline/params.py
      - pipeline/preview.py
      - pipeline/render/__init__.py
      - pipeline/render/skin.py
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/sim
      - pipeline/tables.py
    params:
      - hand
      - synthesize
    outs:
      - ${synthesize.out_dir}
      - ${synthesize.report_dir}
  ingest:
    cmd: python -m stages.ingest
    deps:
      - stages/__init__.py
      - stages/_cli.py
      - stages/ingest.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/camera.py
      - pipeline/executor.py
      - pipeline/hand
      - pipeline/ids.py
      - pipeline/ingest
      - pipeline/params.py
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/tables.py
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
        - stages/__init__.py
        - stages/_cli.py
        - stages/render.py
        - pipeline/__init__.py
        - pipeline/atomic.py
        - pipeline/camera.py
        - pipeline/executor.py
        - pipeline/hand
        - pipeline/ids.py
        - pipeline/ingest
        - pipeline/params.py
        - pipeline/preview.py
        - pipeline/render
        - pipeline/safe_pickle.py
        - pipeline/shards.py
        - pipeline/tables.py
        - ${ingest.out_dir}
        - ${synthesize.out_dir}
      params:
        - hand
        - render
        - shards.count
      outs:
        - ${shards.dir}/render/shard-${item}
  render_merge:
    cmd: python -m stages.shards render
    deps:
      - stages/__init__.py
      - stages/_cli.py
      - stages/shards.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/executor.py
      - pipeline/hand
      - pipeline/ids.py
      - pipeline/params.py
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/tables.py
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
        - stages/_cli.py
        - stages/fit_objects.py
        - pipeline/__init__.py
        - pipeline/atomic.py
        - pipeline/camera.py
        - pipeline/executor.py
        - pipeline/hand
        - pipeline/ids.py
        - pipeline/ingest
        - pipeline/params.py
        - pipeline/preview.py
        - pipeline/render/__init__.py
        - pipeline/render/images.py
        - pipeline/safe_pickle.py
        - pipeline/shards.py
        - pipeline/splat
        - pipeline/tables.py
        - ${ingest.out_dir}
        - ${render.out_dir}
        - ${shards.dir}/render
      params:
        - fit_objects
        - shards.count
      outs:
        - ${shards.dir}/fit_objects/shard-${item}
  fit_objects_merge:
    cmd: python -m stages.shards fit_objects
    deps:
      - stages/__init__.py
      - stages/_cli.py
      - stages/shards.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/executor.py
      - pipeline/hand
      - pipeline/ids.py
      - pipeline/params.py
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/tables.py
      - ${shards.dir}/fit_objects
    params:
      - shards
    outs:
      - ${fit_objects.out_dir}
  fit_hand:
    cmd: python -m stages.fit_hand
    deps:
      - stages/__init__.py
      - stages/_cli.py
      - stages/fit_hand.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/camera.py
      - pipeline/executor.py
      - pipeline/hand
      - pipeline/handsplat
      - pipeline/ids.py
      - pipeline/ingest
      - pipeline/params.py
      - pipeline/preview.py
      - pipeline/render/__init__.py
      - pipeline/render/images.py
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/splat
      - pipeline/tables.py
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
      - stages/_cli.py
      - stages/collision.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/camera.py
      - pipeline/executor.py
      - pipeline/hand
      - pipeline/ids.py
      - pipeline/ingest
      - pipeline/params.py
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/sim/__init__.py
      - pipeline/sim/collision.py
      - pipeline/tables.py
      - ${ingest.out_dir}
      - ${synthesize.report_dir}
    params:
      - collision
    outs:
      - ${collision.out_dir}
  train:
    foreach:  # the paper's Table I variants, at the embedded default's size
      full: {photometric: true, input_size: 128, stride: 7, pose_transl: true}
      no_photometric: {photometric: false, input_size: 128, stride: 7, pose_transl: true}
      input_64: {photometric: true, input_size: 64, stride: 7, pose_transl: true}
      stride_14: {photometric: true, input_size: 128, stride: 14, pose_transl: true}
      no_pose_transl: {photometric: true, input_size: 128, stride: 7, pose_transl: false}
    do:
      cmd: >-
        python -m stages.train train.variant=${key} train.photometric=${item.photometric}
        train.input_size=${item.input_size} train.stride=${item.stride} train.pose_transl=${item.pose_transl}
      deps:
        - stages/__init__.py
        - stages/_cli.py
        - stages/train.py
        - pipeline/__init__.py
        - pipeline/atomic.py
        - pipeline/camera.py
        - pipeline/executor.py
        - pipeline/hand
        - pipeline/handsplat/__init__.py
        - pipeline/handsplat/binding.py
        - pipeline/handsplat/model.py
        - pipeline/handsplat/scene.py
        - pipeline/ids.py
        - pipeline/model
        - pipeline/params.py
        - pipeline/safe_pickle.py
        - pipeline/shards.py
        - pipeline/splat/__init__.py
        - pipeline/splat/brute.py
        - pipeline/splat/compressed.py
        - pipeline/splat/cpu.py
        - pipeline/splat/csrc
        - pipeline/splat/gaussians.py
        - pipeline/splat/losses.py
        - pipeline/splat/ply.py
        - pipeline/splat/reference.py
        - pipeline/splat/render.py
        - pipeline/splat/sh.py
        - pipeline/tables.py
        - ${ingest.out_dir}
        - ${render.out_dir}
        - ${fit_objects.out_dir}
        - ${shards.dir}
        - ${fit_hand.out_dir}
      params:
        - hand
        - train
      outs:
        - ${train.models_dir}/${key}
      metrics:
        - ${train.live_dir}/${key}/metrics.json:
            cache: false
      plots:
        - ${train.live_dir}/${key}/plots/metrics:
            cache: false
            x: step
  evaluate:
    foreach: [full, no_photometric, input_64, stride_14, no_pose_transl]
    do:
      cmd: python -m stages.evaluate evaluate.variant=${item}
      deps:
        - stages/__init__.py
        - stages/_cli.py
        - stages/evaluate.py
        - pipeline/__init__.py
        - pipeline/atomic.py
        - pipeline/camera.py
        - pipeline/executor.py
        - pipeline/hand
        - pipeline/handsplat/__init__.py
        - pipeline/handsplat/binding.py
        - pipeline/handsplat/model.py
        - pipeline/ids.py
        - pipeline/model/__init__.py
        - pipeline/model/backbone.py
        - pipeline/model/checkpoints.py
        - pipeline/model/data.py
        - pipeline/model/denoiser.py
        - pipeline/model/experiment.py
        - pipeline/model/head.py
        - pipeline/model/metrics.py
        - pipeline/model/regressor.py
        - pipeline/model/vit.py
        - pipeline/params.py
        - pipeline/safe_pickle.py
        - pipeline/shards.py
        - pipeline/splat/__init__.py
        - pipeline/splat/compressed.py
        - pipeline/splat/gaussians.py
        - pipeline/splat/ply.py
        - pipeline/splat/sh.py
        - pipeline/tables.py
        - ${ingest.out_dir}
        - ${render.out_dir}
        - ${shards.dir}/render
        - ${train.models_dir}/${item}
      params:
        - hand
        - train
        - evaluate
      outs:
        - ${evaluate.predictions_dir}/${item}.parquet
      metrics:
        - ${evaluate.metrics_dir}/${item}.json:
            cache: false
  simulate:
    cmd: python -m stages.simulate
    deps:
      - stages/__init__.py
      - stages/_cli.py
      - stages/simulate.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/camera.py
      - pipeline/executor.py
      - pipeline/grasp/__init__.py
      - pipeline/grasp/surface.py
      - pipeline/hand
      - pipeline/ids.py
      - pipeline/ingest
      - pipeline/model/__init__.py
      - pipeline/model/data.py
      - pipeline/params.py
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/sim/__init__.py
      - pipeline/sim/capsule_hand.py
      - pipeline/sim/collision.py
      - pipeline/sim/dataset.py
      - pipeline/sim/scene.py
      - pipeline/sim/softhand.py
      - pipeline/sim/trial.py
      - pipeline/tables.py
      - ${ingest.out_dir}
      - ${render.out_dir}
      - ${collision.out_dir}
      - ${evaluate.predictions_dir}
    params:
      - hand
      - simulate
    outs:
      - ${simulate.out_dir}
    metrics:
      - ${simulate.metrics_file}:
          cache: false
  report:
    cmd: python -m stages.report
    deps:
      - stages/__init__.py
      - stages/_cli.py
      - stages/report.py
      - stages/simulate.py
      - pipeline/__init__.py
      - pipeline/atomic.py
      - pipeline/camera.py
      - pipeline/executor.py
      - pipeline/grasp/__init__.py
      - pipeline/grasp/surface.py
      - pipeline/hand
      - pipeline/handsplat/__init__.py
      - pipeline/handsplat/binding.py
      - pipeline/handsplat/model.py
      - pipeline/handsplat/scene.py
      - pipeline/ids.py
      - pipeline/ingest
      - pipeline/model/__init__.py
      - pipeline/model/data.py
      - pipeline/params.py
      - pipeline/preview.py
      - pipeline/render/__init__.py
      - pipeline/render/images.py
      - pipeline/report
      - pipeline/safe_pickle.py
      - pipeline/shards.py
      - pipeline/sim/__init__.py
      - pipeline/sim/capsule_hand.py
      - pipeline/sim/collision.py
      - pipeline/sim/dataset.py
      - pipeline/sim/scene.py
      - pipeline/sim/softhand.py
      - pipeline/sim/trial.py
      - pipeline/splat
      - pipeline/tables.py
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
    params:
      - report
    outs:
      - ${report.out_file}
