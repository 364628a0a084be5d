# One group per stage. Override with `dvc exp run -S ingest.ycb_root=/data/ycb` or
# `python -m stages.ingest ingest.ycb_root=/data/ycb`. See README for every key.
synthesize:
  out_dir: data/embedded        # GraspXL-layout folder of generated objects
  num_objects: 16               # objects, cycling through the shape families
  seed: 0
  texture_size: 256             # texture edge in pixels
ingest:
  graspxl_root: data/embedded   # GraspXL-layout root; empty: $GRASPLAT_GRASPXL_ROOT
  graspxl_convention: original  # original (trans = MANO translation, pose minus hands_mean) | tabletop
  ycb_root: ""                  # YCB-layout root; empty: $GRASPLAT_YCB_ROOT, or no YCB
  ycb_units: auto               # auto | m | cm | mm
  hand_model: ""                # MANO_RIGHT.pkl; empty: $GRASPLAT_MANO_MODEL, or the open hand asset
  cache_hand_npz: false         # keep a pickle-free .npz of the MANO file beside it
  lift_threshold_m: 0.005       # grasp frame: first frame the object has risen this much
  test_fraction: 0.2            # share of objects in the test split (stable hash of the id)
  out_dir: data/tables
