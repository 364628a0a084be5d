"""GraspXL release layout: object folders and mano_<k>.npy grasp sequences."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.core import safe_pickle
from pipeline.core.ids import is_safe_id
from pipeline.core.meshes import MESH_SUFFIXES
from pipeline.ingest.inputs import DEFAULT_LIMITS, InputLimits, range_problem

SEQUENCE_FILE = re.compile(r"^mano_(\d+)\.npy$")
CONVENTIONS = ("original", "tabletop")
MAX_ATTEMPT = 2**31 - 1  # the tables' attempt column is int32
FPS = 100.0
EMBEDDED_MARKER = "grasplat_embedded.json"  # in a root the synthesiser wrote: its objects are "embedded"


class SequenceError(ValueError):
    """A sequence file that cannot be used, with the reason."""


@dataclass(frozen=True)
class ObjectEntry:
    object_id: str
    size_class: str
    mesh_path: Path


@dataclass(frozen=True)
class SequenceEntry:
    object_id: str
    dataset: str
    size_class: str
    attempt: int
    path: Path


@dataclass(frozen=True)
class Sequence:
    """Arrays of one grasp sequence, float32, T frames."""

    hand_rot: np.ndarray  # [T, 3]
    hand_pose: np.ndarray  # [T, 45]
    hand_trans: np.ndarray  # [T, 3]
    object_rot: np.ndarray  # [T, 3]
    object_trans: np.ndarray  # [T, 3]


def find_objects(root: Path) -> tuple[list[ObjectEntry], list[tuple[str, Path, str]]]:
    """Object folders under root/object_dataset/<size>/<id>/, and (item, path, reason) for unusable ones."""
    entries, problems, seen = [], [], {}
    for folder in sorted(Path(root).glob("object_dataset/*/*")):
        if not folder.is_dir():
            continue
        if not is_safe_id(folder.name):
            problems.append((folder.name, folder, "object id is not a safe name"))
            continue
        if folder.name in seen:
            problems.append((folder.name, folder, f"duplicate id: also under object_dataset/{seen[folder.name]}"))
            continue
        seen[folder.name] = folder.parent.name
        meshes = sorted(p for p in folder.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
        named = [p for p in meshes if p.stem == folder.name]
        if not (named or meshes):
            problems.append((folder.name, folder, "folder holds no mesh file"))
            continue
        entries.append(ObjectEntry(folder.name, folder.parent.name, (named or meshes)[0]))
    return entries, problems


def find_sequences(root: Path) -> tuple[list[SequenceEntry], list[tuple[str, Path, str]]]:
    """Sequence files under root/mano_dataset_*/<size>/<id>/mano_<k>.npy, and unusable names."""
    entries, problems, kept = [], [], {}
    canonical_first = sorted(Path(root).glob("mano_dataset_*/*/*/*.npy"),
                             key=lambda p: (p.parent.as_posix(), p.name.startswith("mano_0"), p.name))
    for path in canonical_first:
        folder = path.parent.name
        match = SEQUENCE_FILE.match(path.name)
        key = (folder, path.parents[2].name, int(match[1]) if match else None)
        if not is_safe_id(folder):
            problems.append((folder, path, "object id is not a safe name"))
        elif not match:
            problems.append((folder, path, "file name is not mano_<k>.npy"))
        elif key[2] > MAX_ATTEMPT:
            problems.append((folder, path, f"sequence number {match[1]} is over {MAX_ATTEMPT}"))
        elif key in kept:
            problems.append((folder, path, f"duplicate sequence: {kept[key]} has the same number"))
        else:
            kept[key] = Path(path).relative_to(root).as_posix()
            entries.append(SequenceEntry(folder, key[1], path.parent.parent.name, key[2], path))
    return sorted(entries, key=lambda e: e.path), problems


def _array(group: dict, key: str, width: int, where: str, limits: InputLimits) -> np.ndarray:
    if key not in group:
        raise SequenceError(f"missing key '{where}.{key}'")
    arr = np.asarray(group[key])
    if arr.dtype.kind not in "fiu" or arr.ndim != 2 or arr.shape[1] != width:
        raise SequenceError(f"'{where}.{key}' has shape {arr.shape} and dtype {arr.dtype}, "
                            f"expected (T, {width}) numbers")
    if len(arr) > limits.max_frames:
        raise SequenceError(f"'{where}.{key}' holds {len(arr)} frames, over ingest.max_frames={limits.max_frames}")
    with np.errstate(over="ignore"):  # what overflows float32 is refused just below
        out = arr.astype(np.float32)
    bound = ("max_translation_m", "m") if key == "trans" else ("max_angle_rad", "rad")
    problem = range_problem(out, getattr(limits, bound[0]), *bound)
    if problem:
        raise SequenceError(f"'{where}.{key}' {problem}")
    return out


def read_sequence(path: Path, object_id: str, limits: InputLimits = DEFAULT_LIMITS) -> Sequence:
    """Read one mano_<k>.npy without executing pickled code; raises SequenceError with the reason."""
    try:
        data = safe_pickle.load_npy(path)
    except safe_pickle.UnsafePickleError as exc:
        raise SequenceError(f"unsafe pickle: {exc}") from None
    except Exception as exc:  # truncated or corrupt files fail in numpy or pickle in many ways
        raise SequenceError(f"unreadable .npy: {type(exc).__name__}: {exc}".splitlines()[0]) from None
    if not isinstance(data, dict):
        raise SequenceError(f"expected a dict of arrays, found {type(data).__name__}")
    for key in ("right_hand", object_id):
        if not isinstance(data.get(key), dict):
            raise SequenceError(f"missing {'object' if key == object_id else 'hand'} key '{key}'")
    hand, obj = data["right_hand"], data[object_id]
    seq = Sequence(hand_rot=_array(hand, "rot", 3, "right_hand", limits),
                   hand_pose=_array(hand, "pose", 45, "right_hand", limits),
                   hand_trans=_array(hand, "trans", 3, "right_hand", limits),
                   object_rot=_array(obj, "rot", 3, object_id, limits),
                   object_trans=_array(obj, "trans", 3, object_id, limits))
    lengths = {len(a) for a in vars(seq).values()}
    if len(lengths) != 1 or min(lengths) < 2:
        raise SequenceError(f"arrays disagree on the frame count or hold fewer than 2 frames: {sorted(lengths)}")
    return seq


def to_original_convention(seq: Sequence, convention: str, hands_mean: np.ndarray, rest_wrist: np.ndarray) -> Sequence:
    """Express a sequence in the original release's convention (MANO translation, pose minus hands_mean)."""
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, not {convention!r}")
    if convention == "original":
        return seq
    return Sequence(hand_rot=seq.hand_rot, hand_pose=(seq.hand_pose - hands_mean).astype(np.float32),
                    hand_trans=(seq.hand_trans - rest_wrist).astype(np.float32),
                    object_rot=seq.object_rot, object_trans=seq.object_trans)
