"""The ingest stage's work: GraspXL- and YCB-layout folders into the objects, sequences, grasps and rejects
tables."""

from __future__ import annotations

import errno
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa

from pipeline.core import camera, meshes, tables
from pipeline.core.ids import split_for
from pipeline.core.progress import track
from pipeline.core.rejects import Rejects, display_path
from pipeline.grasp.surface import ObjectSurface
from pipeline.hand import HandLayer
from pipeline.hand.asset import HandAsset
from pipeline.hand.frames import hand_in_object_frame
from pipeline.hand.open_asset import OPEN_ASSET_NAME
from pipeline.ingest import contact, grasps, graspxl, ycb
from pipeline.ingest.inputs import DEFAULT_LIMITS, InputLimits, file_problem, range_problem

log = logging.getLogger("grasplat.ingest")
GRASP_RULE = ("first frame, from the one the fingers have closed in (their summed joint angles have covered "
              f"{grasps.CLOSED_SHARE:.0%} of their rise from frame 0 to their peak), at which the object's height "
              "exceeds its height at that closing frame by lift_threshold_m")
AUTO_SAMPLE = 16  # sequences, spread over the root, that ingest.graspxl_convention=auto measures each convention on


@dataclass(frozen=True)
class IngestResult:
    objects: pa.Table
    sequences: pa.Table
    grasps: pa.Table
    rejects: pa.Table


def _check_synthesis_hand(root: Path | None, hand: HandAsset) -> None:
    """Warn when sequences grasplat synthesised with one hand model are read with another."""
    marker = Path(root) / graspxl.EMBEDDED_MARKER if root else None
    if marker is None or not marker.is_file():
        return
    made_with = json.loads(marker.read_text()).get("hand_model_sha256")
    if made_with and made_with != hand.checksum():
        log.warning("sequences in %s were synthesised with another hand model than %s: their poses and "
                    "translations only fit the hand they were made with", root, hand.name)


def _object_row(object_id: str, info: meshes.MeshInfo, source: str, size_class: str, split: str,
                scale: float, offset: np.ndarray, base: Path, path: Path) -> dict:
    verts = info.vertices * scale - offset
    return {"object_id": object_id, "source": source, "size_class": size_class, "split": split,
            "mesh_path": display_path(path, base),
            "texture_path": display_path(info.texture_path, base) if info.texture_path else None,
            "scale_to_m": scale, "center_offset": offset, "extents": np.ptp(verts, axis=0),
            "num_vertices": len(info.vertices), "num_faces": len(info.faces), "watertight": info.watertight,
            "textured": info.textured, "base_color": info.base_color, "mesh_sha256": info.sha256}


def load_checked_mesh(path: Path, object_id: str, root: Path, limits: InputLimits) -> meshes.MeshInfo:
    """One object's mesh, checked before it is opened and after; any failure is a MeshError with the reason."""
    problem = file_problem(path, root, limits)
    if problem:
        raise meshes.MeshError(problem)
    try:
        info = meshes.load_mesh(path, object_id)
    except meshes.MeshError:
        raise
    except Exception as exc:  # the per-item boundary: whatever one mesh does to the loader is that mesh's reject
        raise meshes.MeshError(f"unreadable mesh: {type(exc).__name__}: {exc}".splitlines()[0]) from None
    if len(info.faces) > limits.max_faces:
        raise meshes.MeshError(f"{len(info.faces)} faces, over ingest.max_faces={limits.max_faces}")
    return info


def _extent_problem(info: meshes.MeshInfo, scale: float, limits: InputLimits) -> str | None:
    with np.errstate(over="ignore", invalid="ignore"):  # what overflows float32 is refused just below
        extents = (np.ptp(info.vertices, axis=0) * scale).astype(np.float32)
    problem = range_problem(extents, limits.max_extent_m, "max_extent_m", "m")
    return f"its extent {problem}" if problem else None


def read_graspxl_objects(root: Path, test_fraction: float, val_fraction: float, base: Path,
                         rejects: Rejects, limits: InputLimits = DEFAULT_LIMITS) -> list[dict]:
    """Object rows of a GraspXL-layout root (meshes already in metres and centred)."""
    entries, problems = graspxl.find_objects(root)
    for item, path, reason in problems:
        rejects.add("object", item, display_path(path, base), reason)
    source = "embedded" if (Path(root) / graspxl.EMBEDDED_MARKER).is_file() else "graspxl"
    rows = []
    for e in track(entries, "objects", unit="object"):
        try:
            info = load_checked_mesh(e.mesh_path, e.object_id, root, limits)
        except meshes.MeshError as exc:
            rejects.add("object", e.object_id, display_path(e.mesh_path, base), str(exc))
            continue
        if problem := _extent_problem(info, 1.0, limits):
            rejects.add("object", e.object_id, display_path(e.mesh_path, base), problem)
            continue
        split = split_for(e.object_id, test_fraction, val_fraction)
        rows.append(_object_row(e.object_id, info, source, e.size_class, split, 1.0, np.zeros(3), base, e.mesh_path))
    return rows


def read_ycb_objects(root: Path, units: str, base: Path, rejects: Rejects,
                     limits: InputLimits = DEFAULT_LIMITS) -> list[dict]:
    """Object rows of a YCB-layout root: units given, or detected per file (with a warning when files disagree),
    recentred on the bounding box."""
    entries, problems = ycb.find_ycb(root)
    for item, path, reason in problems:
        rejects.add("object", item, display_path(path, base), reason)
    loaded = []
    for object_id, path in track(entries, "ycb", unit="object"):
        try:
            loaded.append((object_id, path, load_checked_mesh(path, object_id, root, limits)))
        except meshes.MeshError as exc:
            rejects.add("object", object_id, display_path(path, base), str(exc))
    if not loaded:
        log.warning("YCB root %s: no mesh could be loaded (%d rejected)", root, len(entries) + len(problems))
        return []
    sizes = [float(np.ptp(i.vertices, axis=0).max()) for _, _, i in loaded]
    collection = meshes.detect_scale(sizes, units)
    given = [ycb.urdf_scale(path) if units == "auto" else None for _, path, _ in loaded]
    scales = [u if u is not None else meshes.detect_scale([size], units) for u, size in zip(given, sizes, strict=True)]
    odd = [object_id for (object_id, _, _), scale in zip(loaded, scales, strict=True) if scale != collection]
    log.info("YCB units: %g m per file unit (%s)", collection, "given" if units != "auto" else
             f"detected per file, {sum(u is not None for u in given)} from a URDF scale")
    if odd:
        log.warning("YCB units differ between files: %d of %d are not in %g m units (%s); each is scaled by its "
                    "URDF or its own size", len(odd), len(loaded), collection, ", ".join(odd[:5]))
    rows = []
    for (object_id, path, info), scale in zip(loaded, scales, strict=True):
        if problem := _extent_problem(info, scale, limits):
            rejects.add("object", object_id, display_path(path, base), problem)
            continue
        center = (info.vertices.max(axis=0) + info.vertices.min(axis=0)) / 2 * scale
        rows.append(_object_row(object_id, info, "ycb", "", "zeroshot", scale, center, base, path))
    return rows


@dataclass
class _SequenceColumns:
    """Accumulates per-frame columns of the sequences table and per-sequence grasp rows."""

    convention: str = "original"  # the source convention the frames were converted from
    frames: dict = field(default_factory=lambda: {name: [] for name in tables.SEQUENCES.names})
    grasp_rows: list = field(default_factory=list)

    def add_frames(self, entry: graspxl.SequenceEntry, seq: graspxl.Sequence) -> str:
        n = len(seq.hand_rot)
        seq_id = f"{entry.object_id}/{entry.dataset}/{entry.attempt}"
        for key, value in (("sequence_id", seq_id), ("object_id", entry.object_id), ("dataset", entry.dataset),
                           ("attempt", entry.attempt)):
            self.frames[key] += [value] * n
        self.frames["frame"].append(np.arange(n, dtype=np.int32))
        self.frames["time_s"].append(np.arange(n, dtype=np.float32) / np.float32(graspxl.FPS))
        self.frames["betas"].append(np.zeros((n, 10), np.float32))
        for key in ("hand_rot", "hand_pose", "hand_trans", "object_rot", "object_trans"):
            self.frames[key].append(getattr(seq, key))
        return seq_id

    def columns(self) -> dict:
        return {key: np.concatenate(value) if value and isinstance(value[0], np.ndarray) else value
                for key, value in self.frames.items()}


@dataclass(frozen=True)
class ObjectRef:
    """What reading an object's sequences needs of it: its split, its radius (m) and its mesh file."""

    split: str
    radius: float
    mesh: Path


class _Surfaces:
    """The surface of one object at a time, as sequences come sorted by object; None for a mesh that fails."""

    def __init__(self, root: Path, limits: InputLimits) -> None:
        self.root, self.limits, self.key, self.value = root, limits, None, None

    def get(self, object_id: str, mesh: Path) -> ObjectSurface | None:
        if self.key != object_id:
            try:
                info = load_checked_mesh(mesh, object_id, self.root, self.limits)
                self.key, self.value = object_id, ObjectSurface(info.closed.vertices, info.closed.faces)
            except meshes.MeshError:
                self.key, self.value = object_id, None
        return self.value


def _contact(layer: HandLayer, hand: HandAsset, row: dict, surface: ObjectSurface | None) -> dict:
    """The grasp row's contact columns, NaN without a surface."""
    if surface is None:
        return {"tip_distance": np.full(5, np.nan, np.float32), "max_penetration": np.nan}
    c = contact.measure(contact.posed_vertices(layer, row["hand_rot"], row["hand_pose"], row["hand_trans"]),
                        hand.tip_vertices, surface)
    return {"tip_distance": c.tip_distance, "max_penetration": c.max_penetration}


def _grasp_row(seq_id: str, entry: graspxl.SequenceEntry, seq: graspxl.Sequence, frame: int, split: str,
               rest_wrist: np.ndarray, radius: float) -> dict:
    rot, trans = hand_in_object_frame(seq.hand_rot[frame], seq.hand_trans[frame], seq.object_rot[frame],
                                             seq.object_trans[frame], rest_wrist)
    return {"sequence_id": seq_id, "object_id": entry.object_id, "split": split, "dataset": entry.dataset,
            "attempt": entry.attempt, "num_frames": len(seq.hand_rot), "grasp_frame": frame,
            "lift_height": float(seq.object_trans[frame, 2] - seq.object_trans[0, 2]),
            "hand_rot": rot, "hand_pose": seq.hand_pose[frame], "hand_trans": trans, "betas": np.zeros(10),
            "wrist": trans + rest_wrist, "world_hand_rot": seq.hand_rot[frame],
            "world_hand_trans": seq.hand_trans[frame], "world_object_rot": seq.object_rot[frame],
            "world_object_trans": seq.object_trans[frame],
            "input_camera": camera.sequence_input_camera(seq.object_trans[0], seq.hand_trans[0], rest_wrist,
                                                         radius).reshape(16)}


def _read_one(e: graspxl.SequenceEntry, root: Path, limits: InputLimits) -> graspxl.Sequence:
    """One checked sequence as its file holds it; any failure is a SequenceError with the reason."""
    problem = file_problem(e.path, root, limits)
    if problem:
        raise graspxl.SequenceError(problem)
    try:
        return graspxl.read_sequence(e.path, e.object_id, limits)
    except graspxl.SequenceError:
        raise
    except Exception as exc:  # the per-item boundary: whatever one file does to the reader is that file's reject
        raise graspxl.SequenceError(f"unreadable sequence: {type(exc).__name__}: {exc}".splitlines()[0]) from None


def _grasp(raw: graspxl.Sequence, convention: str, hand: HandAsset, rest_wrist: np.ndarray,
           lift_threshold: float) -> tuple[graspxl.Sequence, int | None]:
    """The sequence in the original convention and its grasp frame (None when the object never rises)."""
    seq = graspxl.to_original_convention(raw, convention, hand.hands_mean, rest_wrist)
    return seq, grasps.grasp_frame(seq.object_trans, seq.hand_pose + hand.hands_mean, lift_threshold)


def resolve_convention(entries: list[graspxl.SequenceEntry], objects: dict[str, ObjectRef], root: Path,
                       hand: HandAsset, lift_threshold: float, limits: InputLimits) -> str:
    """ingest.graspxl_convention=auto: the convention under which the fingertips lie nearest the surface at the
    grasp frames of AUTO_SAMPLE sequences spread over the root, logged with each convention's median."""
    usable = [e for e in entries if e.object_id in objects]
    layer, surfaces, rest_wrist = HandLayer(hand), _Surfaces(root, limits), hand.rest_joints()[0]
    tips: dict[str, list[float]] = {name: [] for name in graspxl.CONVENTIONS}
    for e in usable[::max(1, len(usable) // AUTO_SAMPLE)][:AUTO_SAMPLE]:
        try:
            raw = _read_one(e, root, limits)
        except graspxl.SequenceError:
            continue
        ref = objects[e.object_id]
        for name, found in tips.items():
            seq, frame = _grasp(raw, name, hand, rest_wrist, lift_threshold)
            if frame is not None:
                row = _grasp_row("", e, seq, frame, ref.split, rest_wrist, ref.radius)
                found.append(float(np.median(_contact(layer, hand, row, surfaces.get(e.object_id, ref.mesh))[
                    "tip_distance"])))
    medians = {name: float(np.nanmedian(found)) if np.isfinite(found).any() else np.inf
               for name, found in tips.items()}
    chosen = contact.pick_convention(medians)
    shown = ", ".join(f"{name} {1000 * m:.1f} mm" for name, m in medians.items())
    log.info("ingest.graspxl_convention=auto chose %s: median fingertip distance to the surface at the grasp frame "
             "over %d sampled sequences: %s", chosen, max(map(len, tips.values())), shown)
    return chosen


def read_sequences(root: Path, objects: dict[str, ObjectRef], convention: str, hand: HandAsset,
                   lift_threshold: float, base: Path, rejects: Rejects,
                   limits: InputLimits = DEFAULT_LIMITS) -> _SequenceColumns:
    """Frames and grasp rows (with the loaded hand's contact at the grasp frame) of every usable sequence whose
    object was ingested; convention auto is resolved first."""
    entries, problems = graspxl.find_sequences(root)
    for item, path, reason in problems:
        rejects.add("sequence", item, display_path(path, base), reason)
    if convention == "auto":
        convention = resolve_convention(entries, objects, root, hand, lift_threshold, limits)
    out, layer, surfaces = _SequenceColumns(convention=convention), HandLayer(hand), _Surfaces(root, limits)
    rest_wrist = hand.rest_joints()[0]
    for e in track(entries, "sequences", unit="sequence"):
        item, shown = f"{e.object_id}/{e.dataset}/{e.attempt}", display_path(e.path, base)
        if e.object_id not in objects:
            rejects.add("sequence", item, shown, f"no ingested object '{e.object_id}' for this sequence")
            continue
        try:
            seq, frame = _grasp(_read_one(e, root, limits), convention, hand, rest_wrist, lift_threshold)
        except graspxl.SequenceError as exc:
            rejects.add("sequence", item, shown, str(exc))
            continue
        seq_id = out.add_frames(e, seq)
        if frame is None:
            rejects.add("grasp", seq_id, shown, f"object never rises {lift_threshold * 1000:.1f} mm above its height "
                        "once the fingers have closed")
            continue
        ref = objects[e.object_id]
        row = _grasp_row(seq_id, e, seq, frame, ref.split, rest_wrist, ref.radius)
        out.grasp_rows.append({**row, **_contact(layer, hand, row, surfaces.get(e.object_id, ref.mesh))})
    return out


def _check_contact(root: Path, hand: HandAsset, convention: str, rows: list[dict]) -> None:
    """Warn once when the grasps' fingertips are implausibly far from their objects (a wrong convention or hand),
    or when sequences grasplat did not synthesise are applied to the open hand, with the medians."""
    tips = [float(np.median(r["tip_distance"])) for r in rows if np.isfinite(r["tip_distance"]).all()]
    if not tips:
        return
    depth = f"{1000 * np.nanmedian([r['max_penetration'] for r in rows]):.1f} mm"
    if np.median(tips) > contact.PLAUSIBLE_TIP_M:
        log.warning("at the grasp frames of %d grasps the fingertips lie a median %.1f mm from the surface (a grasp's "
                    "are within %.0f mm) under ingest.graspxl_convention=%s and hand %s: check both (auto picks the "
                    "convention by this measure)", len(tips), 1000 * np.median(tips), 1000 * contact.PLAUSIBLE_TIP_M,
                    convention, hand.name)
    elif hand.name == OPEN_ASSET_NAME and not (Path(root) / graspxl.EMBEDDED_MARKER).is_file():
        log.warning("GraspXL sequences applied to the open hand asset, which is not MANO: at the grasp frames of %d "
                    "grasps its fingertips lie a median %.1f mm from the surface and it reaches a median %s into the "
                    "object; set hand.model to MANO_RIGHT.pkl for the hand they were made with", len(tips),
                    1000 * np.median(tips), depth)


def ingest(graspxl_root: Path | None, convention: str, ycb_root: Path | None, ycb_units: str, hand: HandAsset,
           lift_threshold: float, test_fraction: float, base: Path, val_fraction: float = 0.0,
           limits: InputLimits = DEFAULT_LIMITS) -> IngestResult:
    """Read every input, reject what is broken or past limits with a reason, and build the four tables
    (val_fraction of the objects not in the test split go to the validation split)."""
    if convention not in (*graspxl.CONVENTIONS, "auto"):
        raise ValueError(f"graspxl convention must be one of {(*graspxl.CONVENTIONS, 'auto')}, not {convention!r}")
    if not lift_threshold > 0:
        raise ValueError(f"ingest.lift_threshold_m must be above 0, not {lift_threshold!r}")
    for name, root in (("GraspXL", graspxl_root), ("YCB", ycb_root)):
        if root and not Path(root).exists():
            raise FileNotFoundError(errno.ENOENT, f"{name} root missing", str(root))
        if root and not Path(root).is_dir():
            raise ValueError(f"{name} root is not a folder: {root}")
    rejects = Rejects("ingest")
    rows = read_graspxl_objects(graspxl_root, test_fraction, val_fraction, base, rejects, limits) \
        if graspxl_root else []
    for row in read_ycb_objects(ycb_root, ycb_units, base, rejects, limits) if ycb_root else []:
        if any(r["object_id"] == row["object_id"] for r in rows):
            rejects.add("object", row["object_id"], row["mesh_path"], "duplicate object id")
        else:
            rows.append(row)
    objects = {r["object_id"]: ObjectRef(r["split"], 0.5 * float(np.linalg.norm(r["extents"])),
                                         Path(base) / r["mesh_path"]) for r in rows}
    seqs = read_sequences(graspxl_root, objects, convention, hand, lift_threshold, base, rejects, limits) \
        if graspxl_root else _SequenceColumns(convention="original" if convention == "auto" else convention)
    _check_synthesis_hand(graspxl_root, hand)
    asked = {"requested_convention": "auto"} if convention == "auto" else {}
    convention = seqs.convention
    _check_contact(graspxl_root, hand, convention, seqs.grasp_rows)
    hand_meta = {"hand_model": hand.name, "hand_model_sha256": hand.checksum(),
                 "rest_wrist_J0": [round(float(x), 9) for x in hand.rest_joints()[0]]}
    seq_meta = {"source_convention": convention, **asked, "stored_convention": "original", "fps": graspxl.FPS,
                **({"hand_model": hand.name, "hand_model_sha256": hand.checksum()} if convention != "original" else {})}
    return IngestResult(
        objects=tables.build_table(tables.OBJECTS, tables.rows_to_columns(tables.OBJECTS, rows)),
        sequences=tables.with_metadata(tables.build_table(tables.SEQUENCES, seqs.columns()), seq_meta),
        grasps=tables.with_metadata(
            tables.build_table(tables.GRASPS, tables.rows_to_columns(tables.GRASPS, seqs.grasp_rows)),
            {"grasp_rule": GRASP_RULE, "lift_threshold_m": lift_threshold, "source_convention": convention,
             **asked, **hand_meta}),
        rejects=rejects.table())
