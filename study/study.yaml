# The study's changes to ../params.yaml (every other value is the default's). `python -m tools.study` writes
# params.yaml and dvc.yaml here from this file; `bash setup.sh study` runs them (see ../docs/design/study.md).
synthesize:
  num_objects: 110              # eleven of each of the ten families: about 100 keep five or more grasps
  families: [box, cylinder, bottle, mug, sphere, torus, pot, bowl, spray, roundbox]
  attempts: 6                   # up to six grasps per object after the hold check
  retries: 5
  min_grasps: 5                 # more attempts below five; an object still short is rejected
render:
  object_views: 48              # enough for fits above 30 dB held-out PSNR at 400 steps
  grasp_views: 4
  input_views: 2
fit_objects:
  gaussians: 6000
  iterations: 400
  splits: [train]               # only the objects the photometric loss renders (val L_img is off: train.val_img)
train:
  seeds: [0, 1, 2, 3, 4]
  epochs: 10
  photometric_warmup: 5
  lr_step: 4
  render_size: 64
  photometric_samples: 1
  val_img: none
simulate:
  variants: [full]              # the trials of the full model and both baselines; the curve is measured offline
variants:
  # Table I's three at every training object, then the learning curve's nested subsets (first n by stable hash)
  full: &full {backbone: pretrained, photometric: true, alpha_schedule: true, input_size: 128, stride: 14,
               pose_transl: true, train_objects: 0}
  no_photometric: &nophot {backbone: pretrained, photometric: false, alpha_schedule: false, input_size: 128,
                           stride: 14, pose_transl: true, train_objects: 0}
  schedule_only: &sched {backbone: pretrained, photometric: false, alpha_schedule: true, input_size: 128,
                         stride: 14, pose_transl: true, train_objects: 0}
  full_n6: {<<: *full, train_objects: 6}
  full_n12: {<<: *full, train_objects: 12}
  full_n24: {<<: *full, train_objects: 24}
  no_photometric_n6: {<<: *nophot, train_objects: 6}
  no_photometric_n12: {<<: *nophot, train_objects: 12}
  no_photometric_n24: {<<: *nophot, train_objects: 24}
  schedule_only_n6: {<<: *sched, train_objects: 6}
  schedule_only_n12: {<<: *sched, train_objects: 12}
  schedule_only_n24: {<<: *sched, train_objects: 24}
report:
  study_table1: ""              # the study's own report shows its results once
