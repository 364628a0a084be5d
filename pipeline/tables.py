"""Every Parquet table's schema, in one place, and the deterministic writer they share.

Conventions for all tables: metres, radians, right-handed world with z up; rotations are
axis-angle vectors (MANO's convention); vectors and matrices are fixed-size float32 lists, row-major.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from pipeline import atomic

SCHEMA_VERSION = "1.0"


def vec(n: int) -> pa.DataType:
    """Fixed-size list of n float32 values."""
    return pa.list_(pa.float32(), n)


def _f(name: str, kind: pa.DataType, doc: str, unit: str = "", nullable: bool = False) -> pa.Field:
    meta = {"doc": doc} | ({"unit": unit} if unit else {})
    return pa.field(name, kind, nullable=nullable, metadata=meta)


def _schema(table: str, doc: str, fields: list[pa.Field], sort_by: list[str]) -> pa.Schema:
    return pa.schema(fields, metadata={"table": table, "doc": doc, "schema_version": SCHEMA_VERSION,
                                       "sort_by": ",".join(sort_by)})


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
    _f("split", pa.string(), "train | test (80/20 by hash of object_id) | zeroshot (YCB)"),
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
    _f("grasp_frame", pa.int32(), "first frame whose object height exceeds its start height by lift_threshold_m"),
    _f("lift_height", pa.float32(), "object rise above its start height at the grasp frame", "m"),
    *_HAND,
    _f("wrist", vec(3), "wrist joint position in the object frame (hand_trans + J0)", "m"),
    _f("world_hand_rot", vec(3), "hand_rot in the world frame at the grasp frame", "rad"),
    _f("world_hand_trans", vec(3), "hand_trans in the world frame at the grasp frame", "m"),
    _f("world_object_rot", vec(3), "object orientation in the world at the grasp frame", "rad"),
    _f("world_object_trans", vec(3), "object position in the world at the grasp frame", "m"),
], ["object_id", "dataset", "attempt"])

REJECTS = _schema("rejects", "Inputs that were not ingested, with the reason; everything else was.", [
    _f("stage", pa.string(), "stage that rejected the item"),
    _f("kind", pa.string(), "object | sequence | grasp"),
    _f("item", pa.string(), "object_id or sequence_id, as far as it could be read"),
    _f("file", pa.string(), "offending file"),
    _f("reason", pa.string(), "what is wrong, in one line"),
], ["stage", "kind", "item", "file"])


def fixed_list(values: np.ndarray) -> pa.FixedSizeListArray:
    """Fixed-size float32 list array from a [N, n] array."""
    values = np.ascontiguousarray(values, dtype=np.float32)
    return pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), values.shape[1])


def build_table(schema: pa.Schema, columns: dict[str, Any]) -> pa.Table:
    """Table with exactly the schema's columns, sorted by the schema's sort keys."""
    missing = set(schema.names) ^ set(columns)
    if missing:
        raise KeyError(f"{schema.metadata[b'table'].decode()}: columns do not match the schema: {sorted(missing)}")
    arrays = []
    for field in schema:
        col = columns[field.name]
        if pa.types.is_fixed_size_list(field.type):
            col = fixed_list(np.asarray(col, dtype=np.float32).reshape(-1, field.type.list_size))
        arrays.append(pa.array(col, type=field.type) if not isinstance(col, pa.Array) else col)
    table = pa.Table.from_arrays(arrays, schema=schema)
    keys = schema.metadata[b"sort_by"].decode().split(",")
    return table.sort_by([(k, "ascending") for k in keys]) if table.num_rows else table


def with_metadata(table: pa.Table, extra: dict[str, Any]) -> pa.Table:
    """Table whose schema metadata also holds extra (values JSON-encoded with sorted keys)."""
    meta = dict(table.schema.metadata or {})
    meta.update({k.encode(): json.dumps(v, sort_keys=True).encode() for k, v in extra.items()})
    return table.replace_schema_metadata(meta)


def write_table(table: pa.Table, path: Path) -> None:
    """Write Parquet atomically; identical tables give identical bytes."""
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd", row_group_size=1 << 20)
    atomic.write_bytes(Path(path), buf.getvalue())


def read_table(path: Path) -> pa.Table:
    """Read a table written by write_table."""
    return pq.read_table(path)
