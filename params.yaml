compute:                        # where per-object work runs; no stage depends on it, so switching reruns nothing
  backend: local                # local: each stage's `workers` processes | ray: one Ray task per object
  ray_address: ""               # Ray cluster address; empty: $RAY_ADDRESS, else a local Ray instance (backend ray)
  gpus_per_task: 0              # GPUs per Ray task of work that uses one (fit_objects; render under EGL)
shards:                         # render and fit_objects run as a DVC foreach over shards (render@0, ...)
  ids: [0]                      # 0 .. count-1, one DVC stage each; objects split by a stable hash of their id
  dir: data/shards              # <stage>/shard-<k>/ holds each shard's files; out_dir gets the merged tables
# One group per stage. Override with `dvc exp run -S ingest.ycb_root=/data/ycb` or
# `python -m stages.ingest ingest.ycb_root=/data/ycb`; `python -m stages.<name> --help` lists every key.
inputs:                         # fingerprints of the real inputs below (params or env variables), DVC outside
  out_file: data/inputs.json    # what DVC compares: a changed dataset or MANO file reruns the stages it feeds
hand:
  model: ""                     # MANO_RIGHT.pkl; empty: $GRASPLAT_MANO_MODEL, or the open hand asset
  cache_npz: false              # keep a pickle-free .npz of the MANO file beside it
synthesize:
  out_dir: data/embedded        # GraspXL-layout folder: objects and mano_dataset_1 sequences
  report_dir: data/synth        # grasp_tries.parquet, rejects.parquet, contact_sheets/
  num_objects: 16               # generated objects, cycling through the shape families
  families: [box, cylinder, bottle, mug, sphere, torus]  # in turn; also pot, bowl, spray, roundbox
  seed: 0
  texture_size: 256             # texture edge in pixels
  mesh_root: ""                 # grasp your meshes instead (YCB layout, GraspXL objects, or a flat folder)
  mesh_units: auto              # auto | m | cm | mm, for mesh_root
  attempts: 5                   # grasp attempts per object, each from its own approach direction
  retries: 7                    # a failed attempt is retried from other directions this many times
  min_grasps: 1                 # fewer passing: more attempts from unused directions, then the object is rejected
  steps: 200                    # optimiser steps per grasp
  simulated_check: hold         # keep only grasps the MANO-capsule hand passes in MuJoCo: hold | contact | none
  workers: 2                    # local worker processes (one torch thread each); 1 grasps in-process
ingest:
  graspxl_root: data/embedded   # GraspXL-layout root; empty: $GRASPLAT_GRASPXL_ROOT
  graspxl_convention: original  # original (trans = MANO translation, pose minus hands_mean) | tabletop (trans = wrist,
                                # absolute pose) | auto (the one that puts the fingertips nearest the surface)
  ycb_root: ""                  # YCB-layout root; empty: $GRASPLAT_YCB_ROOT, or no YCB
  ycb_units: auto               # auto | m | cm | mm
  lift_threshold_m: 0.005       # grasp frame: first frame the object has risen this much
  test_fraction: 0.2            # share of objects in the test split (stable hash of the id)
  val_fraction: 0.3             # share of the other objects in the validation split (every choice is made on it)
  max_file_mb: 128              # larger mesh or sequence files are rejected before they are opened
  max_frames: 100000            # frames per sequence (GraspXL's hold a few hundred)
  max_faces: 2000000            # faces per mesh (YCB's google_512k holds 512k)
  max_extent_m: 5.0             # an object's largest side after unit scaling
  max_translation_m: 100.0      # |hand or object translation| in any frame
  max_angle_rad: 12.6           # |axis-angle component| of any rotation (4 pi)
  out_dir: data/tables
render:
  tables_dir: data/tables       # ingest's tables (objects, grasps, sequences)
  out_dir: data/renders         # views.parquet (PNGs in each shard's images.parquet), rejects.parquet
  size: 128                     # image edge in pixels (the paper: 512)
  fov_deg: 40.0                 # vertical field of view of every camera
  supersample: 2                # s x s samples per pixel, averaged (anti-aliasing; OSMesa has none)
  object_views: 64              # views of each object on a sphere (the paper: 200)
  heldout_every: 8              # every n-th object view and hand pose is held out (split test)
  grasp_views: 8                # predefined hand + object viewpoints per grasp
  input_views: 4                # input images per grasp: the canonical camera, then jittered ones (training only)
  hand_poses: 12                # poses of the hand alone (open, grasp poses, synergy samples)
  hand_views: 6                 # views per hand pose
  only: []                      # object ids to render; empty renders all
  shard: 0                      # which of shards.count this run renders (dvc.yaml sets it per shard)
  workers: 2                    # local worker processes (one llvmpipe thread each); 1 renders in-process
fit_objects:
  tables_dir: data/tables       # ingest's objects table
  renders_dir: data/renders     # the render stage's views table and images
  out_dir: data/splats          # objects/<id>.ply, splats.parquet, rejects.parquet, side_by_side/<id>.png
  gaussians: 8000               # initial Gaussians per object, on the mesh surface (densification adds more)
  sh_degree: 2                  # colour SH degree, 0-3
  iterations: 400               # optimiser steps per object, one random training view each
  backend: auto                 # rasteriser: auto (gsplat on CUDA, else the C++ CPU kernel) | cpu | gsplat | reference
  seed: 0
  only: []                      # object ids to fit; empty fits all
  splits: [train, val, test]    # the sets to fit (train: L_img, val: its validation L_img, test: the report's 3DGS
                                # renders of predictions); zeroshot (train.zeroshot_family counts) is left out
  shard: 0                      # which of shards.count this run fits (dvc.yaml sets it per shard)
  workers: 2                    # local worker processes (one torch thread each); 1 fits in-process
fit_hand:
  renders_dir: data/renders     # hand views, hand poses and grasp views
  tables_dir: data/tables       # grasps table (for re-rendering grasp views)
  splats_dir: data/splats       # the objects' fitted models
  out_dir: data/hand_splat      # hand.ply, hand_fit.parquet, grasp_check.parquet, side_by_side.png, grasp_check.png
  per_face: 2                   # Gaussians per mesh face at the start (densification adds more, keeping the face)
  sh_degree: 1
  iterations: 400               # optimiser steps, one random training view each
  backend: auto                 # auto | cpu | gsplat | reference
  seed: 0
collision:
  tables_dir: data/tables       # ingest's objects table
  out_dir: data/collision       # <object_id>/part_NN.obj, collision.parquet, rejects.parquet
  convex_ratio: 0.95            # volume / hull volume above which an object is its own hull
  threshold: 0.05               # CoACD concavity threshold (lower: more, finer parts; its default)
  max_parts: 24                 # most convex parts per object
  seed: 0
  workers: 2
variants:                       # the Table I variants: train@<name> and evaluate@<name> (dvc.yaml), simulated, reported
  full: {backbone: pretrained, photometric: true, alpha_schedule: true, input_size: 128, stride: 7, pose_transl: true,
         train_objects: 0}
  no_photometric: {backbone: pretrained, photometric: false, alpha_schedule: false, input_size: 128, stride: 7,
                   pose_transl: true, train_objects: 0}
  schedule_only: {backbone: pretrained, photometric: false, alpha_schedule: true, input_size: 128, stride: 7,
                  pose_transl: true, train_objects: 0}
# backbone: pretrained (DINOv2 when train.dinov2_checkpoint is set, else EfficientNet-Lite0's ImageNet weights,
# frozen) or small (a CNN trained from scratch); photometric: add the 3DGS photometric loss; alpha_schedule: weight
# L_mano by the alpha schedule (without photometric: the schedule-only control); input_size: input image edge (the
# paper: 512, ablation 224); stride: 7 or 14 (Lite0 and the small CNN: 8 or 16); pose_transl: keep L_pose, L_transl;
# train_objects: train on the first n training objects by stable hash of their ids (nested: a learning curve's
# points; the baselines use the same objects), 0: all of them
# The paper's other ablations (input_64, stride_14, no_pose_transl) and the small CNN (small_cnn) are left out of
# the default run for time; docs/guide.md has the lines that add them.
train:
  variant: full                 # which of variants (dvc.yaml sets it per stage); models/<variant>/, dvclive/<variant>/
  tables_dir: data/tables
  renders_dir: data/renders
  splats_dir: data/splats
  hand_ply: data/hand_splat/hand.ply
  models_dir: models
  live_dir: dvclive
  dinov2_checkpoint: ""         # DINOv2 .pth or .safetensors; empty: $GRASPLAT_DINOV2, or EfficientNet-Lite0
  dvt_checkpoint: ""            # DVT denoiser block .pth (for that DINOv2); empty: $GRASPLAT_DVT, or none
  zeroshot_family: torus        # generated family held out as the zero-shot set when there is no YCB
  seeds: [0, 1]                 # each variant trains once per seed (models/<variant>/seed-<k>/); intervals over them
                                # (two here, for the 15-minute bar; the study's five carry the seed comparisons)
  head_width: 128               # the head's transformer width (its MLP twice that); widen at the paper's scale
  head_layers: 2                # the head's encoder and decoder layers (each)
  photometric_warmup: 0         # epochs of the MANO loss alone before the schedule starts (the paper's 0; chosen
                                # on validation, docs/design/regressor.md)
  epochs: 9                     # the kept epoch is the one with the lowest validation MJE (chosen on validation,
                                # docs/design/regressor.md)
  batch_size: 16                # images per step
  lr: 0.001                     # the head's MLP and a trainable CNN (the paper: 1e-5 for its DINOv2)
  attention_lr: 0.0001          # the head's transformer, queries, projection, heatmap sharpness (1e-3 collapses it)
  weight_decay: 0.01
  lr_step: 7                    # epochs between learning-rate decays (x lr_gamma)
  lr_gamma: 0.7
  render_size: 96               # photometric loss resolution
  photometric_crop: true        # render the square around hand and object (from each view's labels), not the view
  crop_margin: 0.05             # of the square's side, added on every edge
  photometric_samples: 2        # batch members rendered for the photometric loss per step
  val_img: all                  # variants whose validation L_img is rendered each epoch: all | photometric | none
  joints2d_weight: 100.0        # the 2D joint term (ours: soft-argmax joints against the projected ground truth)
  joints2d_scheduled: false     # weight the 2D term by alpha too (else it stays on throughout)
  backend: auto
evaluate:
  variant: full
  predictions_dir: data/predictions
  metrics_dir: metrics
simulate:
  tables_dir: data/tables
  renders_dir: data/renders     # the input cameras that move predictions into the object's frame
  predictions_dir: data/predictions
  collision_dir: data/collision
  out_dir: data/trials          # trials.parquet
  metrics_file: metrics/simulate.json
  baselines_from: full          # the mean and retrieval baselines are tried from this variant's predictions
  variants: []                  # variants whose predictions are tried; empty: all
  hands: [mano_capsule, softhand]  # also shadow, allegro: Menagerie's hands, read from menagerie_root
  menagerie_root: ""            # a mujoco_menagerie copy (shadow_hand/, wonik_allegro/); needed for shadow, allegro
  save_mjcf: []                 # trials to write as MJCF for mujoco.viewer: "variant/method/grasp_id" or a grasp id
  timestep: 0.004               # s (DexGraspBench's)
  solver: newton                # newton | cg | pgs
  cone: elliptic                # elliptic | pyramidal
  friction: 1.5                 # sliding friction of hand and object (MuJoCo combines by max)
  torsional_friction: 0.05      # m; resists turning about a contact's normal (condim 4)
  condim: 4                     # contact dimensions: 3 sliding only, 4 adds torsional, 6 rolling
  impratio: 10.0                # friction-to-normal impedance ratio (above 1: less slip)
  contact_timeconst: 0.01       # s, MuJoCo solref time constant of every contact and of the pin (>= 2 timesteps)
  density: 400.0                # kg/m^3 of every object
  finger_kp: 5.0                # N m / rad of the MANO-capsule hand's finger servos
  open_angle: 0.15              # rad each finger joint starts opened from the grasp (the pre-grasp)
  squeeze: 0.1                  # rad beyond the grasp's pose the fingers close to
  hold_time: 0.5                # s of force per direction
  hold_force_g: 1.0             # force along +-x, +-y, +-z in object weights
  max_penetration_m: 0.01       # deeper at the grasp: failure "penetration"
  min_fingers: 2                # the paper's rule: at least two fingers touch
  max_displacement_m: 0.02      # hold rule: the object moves less than this ...
  max_rotation_deg: 15.0        # ... and turns less than this, in every direction
  workers: 2
compare:
  predictions_dir: data/predictions
  trials_file: data/trials/trials.parquet
  reference: full               # the variant each other one is compared with, paired over seeds
  resamples: 2000               # object-cluster bootstrap resamples of the model-minus-baseline intervals
  out_file: metrics/table1.json # Table I with intervals, tests and one sentence per comparison
  rows_dir: metrics/table       # Table I as one <method>.json per row, the same keys in each: dvc metrics show
report:
  out_file: data/report/index.html  # one self-contained page: images embedded, plots as inline SVG
  snapshots: 4                  # MuJoCo trial snapshots (per hand: a ground-truth success, a model failure)
  gallery_objects: 24           # objects in the gallery at most (test and zero-shot first); the tables hold all
  backend: auto                 # 3DGS rasteriser of the gallery's grasp renders: auto | cpu | gsplat | reference
  study_table1: study/published/table1.json  # the study's committed Table I and curve, shown beside this run's
