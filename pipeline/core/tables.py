"""Every Parquet table's schema, in one place, and the deterministic writer they share.

Conventions for all tables: metres, radians, right-handed world with z up; rotations are
axis-angle vectors (MANO's convention); vectors and matrices are fixed-size float32 lists, row-major.
"""

from __future__ import annotations

import errno
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from pipeline.core import atomic
from pipeline.core.ids import is_safe_id

SCHEMA_VERSION = "1.6"  # 1.6: trials.retarget_residual_m; 1.5: grasps.tip_distance and max_penetration


def vec(n: int) -> pa.DataType:
    """Fixed-size list of n float32 values."""
    return pa.list_(pa.float32(), n)


def _f(name: str, kind: pa.DataType, doc: str, unit: str = "", nullable: bool = False) -> pa.Field:
    meta = {"doc": doc} | ({"unit": unit} if unit else {})
    return pa.field(name, kind, nullable=nullable, metadata=meta)


def _schema(table: str, doc: str, fields: list[pa.Field], sort_by: list[str],
            extra: dict[str, str] | None = None) -> pa.Schema:
    return pa.schema(fields, metadata={"table": table, "doc": doc, "schema_version": SCHEMA_VERSION,
                                       "sort_by": ",".join(sort_by), **(extra or {})})


_HAND = [
    _f("hand_rot", vec(3), "MANO global orientation, axis-angle, pivoting about the wrist joint J0", "rad"),
    _f("hand_pose", vec(45), "15 MANO joint rotations (axis-angle, parent-relative, MANO joint order); "
       "stored minus the hand model's hands_mean (original GraspXL convention: use flat_hand_mean=False)", "rad"),
    _f("hand_trans", vec(3), "MANO translation (the wrist is at hand_trans + J0 of the rest hand)", "m"),
    _f("betas", vec(10), "MANO shape coefficients"),
]

OBJECTS = _schema("objects", "One row per object mesh, in metres after scale_to_m and center_offset.", [
    _f("object_id", pa.string(), "object identifier: GraspXL uid, generated name or YCB folder"),
    _f("source", pa.string(), "embedded | graspxl | ycb"),
    _f("size_class", pa.string(), "GraspXL size folder (small, medium, large); empty for YCB"),
    _f("split", pa.string(), "train | val | test (by a stable hash of object_id: ingest.test_fraction, then "
       "ingest.val_fraction of the rest) | zeroshot (YCB)"),
    _f("mesh_path", pa.string(), "mesh file, relative to the project root when inside it"),
    _f("texture_path", pa.string(), "diffuse texture image; null when untextured or embedded in the mesh file",
       nullable=True),
    _f("scale_to_m", pa.float32(), "factor from file units to metres"),
    _f("center_offset", vec(3), "subtracted after scaling: v_m = v_file * scale_to_m - center_offset", "m"),
    _f("extents", vec(3), "axis-aligned bounding-box size", "m"),
    _f("num_vertices", pa.int32(), "vertex count as stored"),
    _f("num_faces", pa.int32(), "triangle count"),
    _f("watertight", pa.bool_(), "closed two-manifold once vertices at equal positions are merged"),
    _f("textured", pa.bool_(), "has a diffuse texture with UV coordinates"),
    _f("base_color", vec(3), "mean texture colour, or the documented fallback colour when untextured (sRGB 0-1)"),
    _f("mesh_sha256", pa.string(), "SHA-256 of the mesh file's bytes"),
], ["object_id"])

SEQUENCES = _schema("sequences", "One row per frame of a grasp sequence (100 Hz), world frame z up.", [
    _f("sequence_id", pa.string(), "<object_id>/<dataset>/<attempt>"),
    _f("object_id", pa.string(), "object grasped"),
    _f("dataset", pa.string(), "GraspXL sequence folder, e.g. mano_dataset_1"),
    _f("attempt", pa.int32(), "k of mano_<k>.npy"),
    _f("frame", pa.int32(), "frame index from 0"),
    _f("time_s", pa.float32(), "frame / fps", "s"),
    *_HAND,
    _f("object_rot", vec(3), "object orientation, axis-angle: v_world = R(object_rot) v + object_trans", "rad"),
    _f("object_trans", vec(3), "object position", "m"),
], ["object_id", "dataset", "attempt", "frame"])

GRASPS = _schema("grasps", "One row per sequence: the hand at the grasp frame, in the object's own frame.", [
    _f("sequence_id", pa.string(), "<object_id>/<dataset>/<attempt>"),
    _f("object_id", pa.string(), "object grasped"),
    _f("split", pa.string(), "the object's split"),
    _f("dataset", pa.string(), "GraspXL sequence folder"),
    _f("attempt", pa.int32(), "k of mano_<k>.npy"),
    _f("num_frames", pa.int32(), "frames in the sequence"),
    _f("grasp_frame", pa.int32(), "first frame, once the fingers have closed, whose object height exceeds its "
       "height at the closing frame by lift_threshold_m (the table's grasp_rule)"),
    _f("lift_height", pa.float32(), "object rise above its start height at the grasp frame", "m"),
    _f("tip_distance", vec(5), "distance of each fingertip vertex of the loaded hand to the object's surface at the "
       "grasp frame, thumb to pinky (near 0 for a grasp; MANO sequences on the open hand sit 9-14 mm off); NaN when "
       "the mesh could not be read again", "m"),
    _f("max_penetration", pa.float32(), "depth of the loaded hand's deepest vertex inside the object at the grasp "
       "frame (inside: one ray's parity on a closed mesh, the majority of 9 rays on one with holes); NaN as above",
       "m"),
    *_HAND,
    _f("wrist", vec(3), "wrist joint position in the object frame (hand_trans + J0)", "m"),
    _f("world_hand_rot", vec(3), "hand_rot in the world frame at the grasp frame", "rad"),
    _f("world_hand_trans", vec(3), "hand_trans in the world frame at the grasp frame", "m"),
    _f("world_object_rot", vec(3), "object orientation in the world at the grasp frame", "rad"),
    _f("world_object_trans", vec(3), "object position in the world at the grasp frame", "m"),
    _f("input_camera", vec(16), "canonical input camera (pipeline.core.camera.sequence_input_camera): camera-to-world "
       "row-major, OpenCV axes, world frame, looking at the object's start position so that the hand enters the "
       "image from the bottom right", "m"),
], ["object_id", "dataset", "attempt"])

GRASP_TRIES = _schema("grasp_tries", "One row per optimised grasp of the synthesiser, passing or not.", [
    _f("object_id", pa.string(), "object grasped"),
    _f("attempt", pa.int32(), "attempt slot, 1-based (five per object by default)"),
    _f("try_index", pa.int32(), "0 for a slot's first try; retries come from other approach directions"),
    _f("candidate", pa.int32(), "index of the approach direction (pipeline.grasp.init.approach_direction)"),
    _f("approach", vec(3), "unit direction from the object towards the incoming hand, object frame"),
    _f("passed", pa.bool_(), "meets every geometric criterion (see pipeline.grasp.quality)"),
    _f("reason", pa.string(), "'ok' or the failed criteria"),
    _f("contacts", pa.string(), "digits within 3 mm of the surface, thumb to pinky (T I M R P, '.' if not)"),
    _f("num_contacts", pa.int32(), "number of digits in contact"),
    _f("max_penetration", pa.float32(), "deepest hand vertex inside the object", "m"),
    _f("pad_distance", vec(5), "signed distance of each digit's pad to the surface, thumb to pinky", "m"),
    _f("opposition", pa.float32(), "best -cos between the thumb's contact normal and another digit's"),
    _f("hand_rot", vec(3), "MANO global orientation in the object frame, axis-angle", "rad"),
    _f("hand_pose", vec(45), "absolute MANO joint rotations (flat hand mean), axis-angle", "rad"),
    _f("hand_trans", vec(3), "MANO translation in the object frame", "m"),
    _f("sequence_file", pa.string(), "the written mano_<k>.npy for a passing final try, else empty (also when the "
       "object had fewer passing grasps than synthesize.min_grasps)"),
    _f("input_camera", vec(16), "canonical input camera, camera-to-world row-major, OpenCV axes, world frame "
       "of the sequence; the hand enters from the bottom right; NaN for tries that were not written", "m"),
], ["object_id", "attempt", "try_index"])

VIEWS = _schema("views", "One row per rendered view: object alone, hand alone, hand and object, or input image.", [
    _f("view_id", pa.string(), "unique id, also the file stem"),
    _f("kind", pa.string(), "object | hand | grasp | input (the canonical input image) | input_aug (an input "
       "image from a jittered camera, for training)"),
    _f("object_id", pa.string(), "object shown; null for hand views", nullable=True),
    _f("grasp_id", pa.string(), "sequence_id of the grasp shown; null for object and hand views", nullable=True),
    _f("pose_id", pa.int32(), "hand_poses row shown in a hand view; null otherwise", nullable=True),
    _f("split", pa.string(), "train | test (held-out views for evaluation)"),
    _f("images_file", pa.string(), "view_images Parquet file holding this view's PNGs (image, depth, mask), "
       "relative to the project root when inside it"),
    _f("width", pa.int32(), "pixels"),
    _f("height", pa.int32(), "pixels"),
    _f("intrinsics", vec(4), "fx, fy, cx, cy in pixels; pixel centres at integer + 0.5", "px"),
    _f("camera_to_world", vec(16), "row-major 4x4, OpenCV axes (x right, y down, z forward), in the object's "
       "own frame (the mesh file's coordinates, metres); for hand views in the hand layer's output frame", "m"),
], ["kind", "view_id"])


def png_struct() -> pa.DataType:
    """An image as Hugging Face `datasets` stores one (its Image feature): PNG bytes and a file name."""
    return pa.struct([pa.field("bytes", pa.binary()), pa.field("path", pa.string())])


IMAGE_COLUMNS = ("image", "depth", "mask")
HF_IMAGE_FEATURES = json.dumps({"info": {"features": {c: {"_type": "Image"} for c in IMAGE_COLUMNS}}})
VIEW_IMAGES = _schema("view_images", "The PNGs of rendered views, one row per view, in the layout Hugging Face "
                      "`datasets` reads as images (the schema's `huggingface` metadata names the Image columns).", [
    _f("view_id", pa.string(), "the views table's view"),
    _f("kind", pa.string(), "the view's kind (views table)"),
    _f("object_id", pa.string(), "object shown; null for hand views", nullable=True),
    _f("grasp_id", pa.string(), "grasp shown; null for object and hand views", nullable=True),
    _f("split", pa.string(), "the view's split (views table)"),
    _f("image", png_struct(), "8-bit RGB PNG, white background; path: <object or hand>/<view_id>_rgb.png, the "
       "name the loose-PNG export writes", nullable=True),
    _f("depth", png_struct(), "16-bit PNG: linear depth along the view axis in units of 0.1 mm, 0 = none; path "
       "<object or hand>/<view_id>_depth.png", "0.1 mm", nullable=True),
    _f("mask", png_struct(), "8-bit PNG labels: 0 background, 1 object, 2 hand; path "
       "<object or hand>/<view_id>_mask.png", nullable=True),
], ["object_id", "view_id"], {"huggingface": HF_IMAGE_FEATURES})

SPLATS = _schema("splats", "One row per object fitted as 3D Gaussians (INRIA PLY), with held-out quality.", [
    _f("object_id", pa.string(), "object fitted"),
    _f("ply_path", pa.string(), "INRIA-layout 3DGS PLY in the object's own frame (metres)"),
    _f("gaussians", pa.int32(), "Gaussian count after densification and pruning"),
    _f("sh_degree", pa.int32(), "spherical-harmonic degree of the colours"),
    _f("iterations", pa.int32(), "optimiser steps of the kept fit"),
    _f("attempts", pa.int32(), "1, or 2 when the first fit diverged and was retried with safer settings"),
    _f("train_views", pa.int32(), "object views fitted"),
    _f("heldout_views", pa.int32(), "object views held out (views split = test)"),
    _f("psnr", pa.float32(), "mean PSNR over the held-out views, white background", "dB"),
    _f("ssim", pa.float32(), "mean SSIM over the held-out views (11 x 11 Gaussian window)"),
    _f("backend", pa.string(), "rasteriser backend used: cpu | gsplat | reference"),
], ["object_id"])

HAND_FIT = _schema("hand_fit", "Held-out hand views rendered by the fitted face-bound hand model.", [
    _f("view_id", pa.string(), "hand view (views table), of a held-out pose"),
    _f("pose_id", pa.int32(), "hand_poses row shown"),
    _f("psnr", pa.float32(), "PSNR of the model's render against the view, white background", "dB"),
    _f("ssim", pa.float32(), "SSIM of the same pair (11 x 11 Gaussian window)"),
], ["view_id"])

GRASP_CHECK = _schema("grasp_check", "Grasp views re-rendered from 3DGS: the fitted hand posed by the grasp "
                      "and the object's fitted model, against the render stage's image.", [
    _f("view_id", pa.string(), "grasp view (views table)"),
    _f("object_id", pa.string(), "object of the grasp"),
    _f("grasp_id", pa.string(), "sequence_id of the grasp"),
    _f("psnr", pa.float32(), "PSNR of the 3DGS render against the rendered grasp image", "dB"),
    _f("ssim", pa.float32(), "SSIM of the same pair"),
], ["view_id"])

PREDICTIONS = _schema("predictions", "One row per grasp and method: predicted and ground-truth MANO parameters "
                      "and joints, in the input camera's frame (OpenCV axes), with the per-grasp errors.", [
    _f("method", pa.string(), "model | mean (training-set mean grasp) | retrieval (nearest training image)"),
    _f("variant", pa.string(), "the trained variant (the baselines use its backbone and split)"),
    _f("seed", pa.int32(), "training seed of the model (the baselines: of the model whose backbone they use)"),
    _f("grasp_id", pa.string(), "sequence_id of the grasp"),
    _f("object_id", pa.string(), "object grasped"),
    _f("family", pa.string(), "shape family of a generated object (box, mug, ...), else other"),
    _f("split", pa.string(), "test | zeroshot"),
    _f("pred_global_orient", vec(3), "predicted MANO global rotation, axis-angle", "rad"),
    _f("gt_global_orient", vec(3), "ground-truth MANO global rotation, axis-angle", "rad"),
    _f("pred_hand_pose", vec(45), "predicted joint rotations, axis-angle minus hands_mean (the grasps table's "
       "convention)", "rad"),
    _f("gt_hand_pose", vec(45), "ground-truth joint rotations, same convention", "rad"),
    _f("pred_transl", vec(3), "predicted MANO translation", "m"),
    _f("gt_transl", vec(3), "ground-truth MANO translation", "m"),
    _f("pred_joints", vec(63), "predicted 21 joints x (x, y, z), MANO order then tips", "m"),
    _f("gt_joints", vec(63), "ground-truth 21 joints", "m"),
    _f("mje_cm", pa.float32(), "mean joint error over the 21 joints", "cm"),
    _f("rre_deg", pa.float32(), "geodesic wrist-rotation error", "deg"),
    _f("transl_cm", pa.float32(), "wrist translation error", "cm"),
    _f("root_mje_cm", pa.float32(), "mean joint error with both wrists moved to the origin (shape and "
       "orientation)", "cm"),
    _f("pa_mje_cm", pa.float32(), "mean joint error after the best similarity alignment (Procrustes: "
       "articulation only)", "cm"),
    _f("nearest_mje_cm", pa.float32(), "mean joint error to the nearest ground-truth grasp of the same object",
       "cm"),
    _f("nearest_rre_deg", pa.float32(), "wrist rotation error to the nearest ground-truth grasp of the same "
       "object", "deg"),
], ["method", "seed", "split", "grasp_id"])

HAND_POSES = _schema("hand_poses", "Hand poses rendered alone for the hand model's 3DGS fit.", [
    _f("pose_id", pa.int32(), "pose index"),
    _f("source", pa.string(), "open | grasp | random (synergy samples inside the joint limits)"),
    _f("split", pa.string(), "train | test (held-out poses)"),
    _f("hand_pose", vec(45), "absolute MANO joint rotations (flat hand mean), axis-angle; global rotation and "
       "translation are zero", "rad"),
], ["pose_id"])

COLLISION = _schema("collision", "One row per object: its convex collision parts for MuJoCo.", [
    _f("object_id", pa.string(), "object"),
    _f("method", pa.string(), "hull (nearly convex: its convex hull) | coacd (CoACD's parts) | hull_fallback "
       "(CoACD failed: the hull, see note)"),
    _f("parts", pa.int32(), "number of convex parts"),
    _f("part_paths", pa.list_(pa.string()), "OBJ file of each part, object frame, metres"),
    _f("volume_ratio", pa.float32(), "summed part volume over the mesh's volume (NaN when the mesh is not closed)"),
    _f("note", pa.string(), "why a fallback was taken; empty otherwise"),
], ["object_id"])

TRIALS = _schema("trials", "One row per simulated grasp trial (MuJoCo): a hand model placed by a grasp, closed on "
                 "the object, then held against forces along +x, -x, +y, -y, +z, -z of the object's frame.", [
    _f("variant", pa.string(), "trained variant whose prediction this is; ground_truth for the dataset's grasps"),
    _f("method", pa.string(), "model | mean | retrieval | ground_truth"),
    _f("seed", pa.int32(), "training seed of the model's prediction; the first seed for the baselines, -1 for "
       "ground truth"),
    _f("hand", pa.string(), "the trial hand: a name of pipeline.sim.hands.HANDS (Menagerie's hands retargeted)"),
    _f("grasp_id", pa.string(), "sequence_id of the grasp"),
    _f("object_id", pa.string(), "object grasped"),
    _f("split", pa.string(), "train | val | test | zeroshot"),
    _f("contact_success", pa.bool_(), "the paper's rule: at least two fingers touch the object after closing"),
    _f("hold_success", pa.bool_(), "the stricter rule: also held within the displacement and rotation limits in "
       "all six directions"),
    _f("failure", pa.string(), "empty on success; nan_prediction | penetration | few_contacts | pushed_out | "
       "dropped | sim_warning (MuJoCo warned: not scored) | sim_error (the scene or the trial could not run; fails)"),
    _f("fingers_touching", pa.int32(), "fingers (thumb to pinky) touching after closing"),
    *[_f(f"touch_{f}", pa.bool_(), f"the {f} touches the object after closing")
      for f in ("thumb", "index", "middle", "ring", "pinky")],
    _f("penetration_m", pa.float32(), "deepest point of the hand inside the object at the grasp", "m"),
    _f("displacement_m", vec(6), "object displacement per hold direction (+x, -x, +y, -y, +z, -z); NaN when no "
       "hold was run", "m"),
    _f("rotation_deg", vec(6), "object rotation per hold direction; NaN when no hold was run", "deg"),
    _f("sim_seconds", pa.float32(), "simulated time of the trial", "s"),
    _f("retarget_residual_m", pa.float32(), "robot hands: median over fingertips of the retargeted tip's distance "
       "to MANO's; NaN for the MANO-capsule and SoftHand-like hands", "m"),
], ["variant", "method", "seed", "hand", "grasp_id"])

REJECTS = _schema("rejects", "Inputs that were not ingested, with the reason; everything else was.", [
    _f("stage", pa.string(), "stage that rejected the item"),
    _f("kind", pa.string(), "object | sequence | grasp | view"),
    _f("item", pa.string(), "object_id or sequence_id, as far as it could be read"),
    _f("file", pa.string(), "offending file"),
    _f("reason", pa.string(), "what is wrong, in one line"),
], ["stage", "kind", "item", "file"])


def fixed_list(values: np.ndarray) -> pa.FixedSizeListArray:
    """Fixed-size float32 list array from a [N, n] array."""
    values = np.ascontiguousarray(values, dtype=np.float32)
    return pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), values.shape[1])


def rows_to_columns(schema: pa.Schema, rows: list[dict]) -> dict:
    """Column lists, in schema order, from row dicts (build_table turns vector columns into arrays)."""
    return {f.name: [r[f.name] for r in rows] for f in schema}


def build_table(schema: pa.Schema, columns: dict[str, Any]) -> pa.Table:
    """Table with exactly the schema's columns, sorted by the schema's sort keys."""
    missing = set(schema.names) ^ set(columns)
    if missing:
        raise KeyError(f"{schema.metadata[b'table'].decode()}: columns do not match the schema: {sorted(missing)}")
    arrays = []
    for field in schema:
        col = columns[field.name]
        if pa.types.is_fixed_size_list(field.type):
            values = np.asarray(col, dtype=np.float32)
            col = fixed_list(values.reshape(len(values), field.type.list_size))
        arrays.append(pa.array(col, type=field.type) if not isinstance(col, pa.Array) else col)
    return sort_rows(pa.Table.from_arrays(arrays, schema=schema))


def sort_rows(table: pa.Table) -> pa.Table:
    """The table's rows sorted by its schema's sort keys."""
    keys = table.schema.metadata[b"sort_by"].decode().split(",")
    return table.sort_by([(k, "ascending") for k in keys]) if table.num_rows else table


def with_metadata(table: pa.Table, extra: dict[str, Any]) -> pa.Table:
    """Table whose schema metadata also holds extra (values JSON-encoded with sorted keys)."""
    meta = dict(table.schema.metadata or {})
    meta.update({k.encode(): json.dumps(v, sort_keys=True).encode() for k, v in extra.items()})
    return table.replace_schema_metadata(meta)


def write_table(table: pa.Table, path: Path, row_group_size: int = 1 << 20) -> None:
    """Write Parquet atomically; identical tables give identical bytes."""
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd", row_group_size=row_group_size)
    atomic.write_bytes(Path(path), buf.getvalue())


class TableError(ValueError):
    """A table that may not be trusted downstream (an unsafe object id, a repeated key), naming the file."""


def table_problem(table: pa.Table) -> str | None:
    """Why a table read back may not be used: an object_id that is not a safe name (it becomes file names), or
    rows repeating the sort keys, which are each table's key (rejects aside); None when it is sound."""
    if "object_id" in table.column_names:
        bad = sorted(v for v in pc.unique(table.column("object_id")).to_pylist() if v is not None and not is_safe_id(v))
        if bad:
            return f"object_id {bad[0]!r} is not a safe name"
    meta = table.schema.metadata or {}
    keys = meta.get(b"sort_by", b"").decode().split(",")
    if meta.get(b"table") == b"rejects" or not table.num_rows or not set(keys) <= set(table.column_names):
        return None
    counts = table.group_by(keys).aggregate([([], "count_all")])
    repeated = counts.filter(pc.greater(counts.column("count_all"), 1))
    if repeated.num_rows:
        first = {k: repeated.column(k)[0].as_py() for k in keys}
        return f"{repeated.num_rows} keys appear more than once, e.g. {first}"
    return None


def read_table(path: Path) -> pa.Table:
    """Read a table written by write_table; raises FileNotFoundError (its filename set) when there is none, and
    TableError naming the file when table_problem finds one."""
    if not Path(path).is_file():
        raise FileNotFoundError(errno.ENOENT, "no such table", str(path))
    table = pq.read_table(path)
    problem = table_problem(table)
    if problem:
        raise TableError(f"{path}: {problem}")
    return table
