# grasplat pipeline. `dvc repro` runs it all; `python -m stages.<name>` runs one stage.
stages:
  synthesize:
    cmd: python -m stages.synthesize
    deps:
      - stages/synthesize.py
      - stages/_cli.py
      - pipeline/objects
      - pipeline/grasp
      - pipeline/hand
      - pipeline/ingest
      - pipeline/sim
      - pipeline/camera.py
      - pipeline/preview.py
      - pipeline/tables.py
      - pipeline/atomic.py
      - pipeline/params.py
    params:
      - hand
      - synthesize
    outs:
      - ${synthesize.out_dir}
      - ${synthesize.report_dir}
  ingest:
    cmd: python -m stages.ingest
    deps:
      - stages/ingest.py
      - stages/_cli.py
      - pipeline/ingest
      - pipeline/hand
      - pipeline/camera.py
      - pipeline/tables.py
      - pipeline/safe_pickle.py
      - pipeline/atomic.py
      - pipeline/params.py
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
        - stages/render.py
        - stages/_cli.py
        - pipeline/render
        - pipeline/hand
        - pipeline/ingest
        - pipeline/camera.py
        - pipeline/executor.py
        - pipeline/shards.py
        - pipeline/preview.py
        - pipeline/tables.py
        - pipeline/atomic.py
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
      - stages/shards.py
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
        - stages/fit_objects.py
        - stages/_cli.py
        - pipeline/splat
        - pipeline/ingest
        - pipeline/render/images.py
        - pipeline/executor.py
        - pipeline/shards.py
        - pipeline/preview.py
        - pipeline/tables.py
        - pipeline/atomic.py
        - pipeline/params.py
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
      - stages/shards.py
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
      - stages/fit_hand.py
      - stages/_cli.py
      - pipeline/handsplat
      - pipeline/splat
      - pipeline/hand
      - pipeline/render/images.py
      - pipeline/preview.py
      - pipeline/tables.py
      - pipeline/atomic.py
      - pipeline/params.py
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
      - stages/collision.py
      - stages/_cli.py
      - pipeline/sim/collision.py
      - pipeline/ingest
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
        - stages/train.py
        - stages/_cli.py
        - pipeline/model
        - pipeline/handsplat
        - pipeline/splat
        - pipeline/hand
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
        - stages/evaluate.py
        - stages/_cli.py
        - pipeline/model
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
      - stages/simulate.py
      - stages/_cli.py
      - pipeline/sim
      - pipeline/hand
      - pipeline/model/data.py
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
      - stages/report.py
      - stages/simulate.py
      - stages/_cli.py
      - pipeline/report
      - pipeline/sim
      - pipeline/handsplat
      - pipeline/splat
      - pipeline/hand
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
