"""Reading and writing 3DGS models in the INRIA PLY layout, readable by standard splat viewers.

Written layout: binary little-endian float32 properties x y z nx ny nz f_dc_0..2 f_rest_0..(3K-4) opacity
scale_0..2 rot_0..3 (K = (degree + 1)^2 spherical-harmonic coefficients per channel; f_rest is
channel-major; nx ny nz only when the model has normals: a file read without them is written without them),
then any extra per-Gaussian properties (a face index, say). Header comments and obj_info lines are kept, so an
INRIA-layout file read and written back comes out byte for byte. Opacity is a logit,
scales are logs, rot is an unnormalised w, x, y, z quaternion; colour = 0.28209479 * SH0 + 0.5.
Infinite opacity logits, which some real files hold, are clamped to +-OPACITY_LOGIT_LIMIT; NaN
anywhere, or infinity elsewhere, is refused, as are element lines without a row count, a property named twice,
normals short of nx, ny and nz, and paths that are not regular files (a FIFO is never opened). Read also:
big-endian and ASCII files, elements before or after the vertex element, other property types, and SuperSplat's
compressed layout (pipeline.splat.compressed).
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.core import atomic
from pipeline.splat import compressed

OPACITY_LOGIT_LIMIT = 20.0  # sigmoid(20) = 1 - 2e-9: fully opaque for every practical purpose
_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2", "ushort": "u2",
          "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4",
          "double": "f8", "float64": "f8"}
_REQUIRED = ["x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2",
             "rot_0", "rot_1", "rot_2", "rot_3"]


class PlyError(ValueError):
    """A file that is not a readable Gaussian-splat PLY, with the reason."""


@dataclass
class Splats:
    """Gaussian parameters as stored (activations not applied)."""

    means: np.ndarray  # [N, 3]
    quats: np.ndarray  # [N, 4] w, x, y, z, unnormalised
    log_scales: np.ndarray  # [N, 3]
    opacity_logits: np.ndarray  # [N]
    sh: np.ndarray  # [N, K, 3] spherical-harmonic coefficients, K = (degree + 1)^2
    normals: np.ndarray | None  # [N, 3] (unused by renderers, kept for round trips); None: the file had none
    extras: dict[str, np.ndarray] = field(default_factory=dict)  # name -> [N] extra properties
    comments: dict[str, str] = field(default_factory=dict)  # header lines "comment key=value"
    notes: tuple[str, ...] = ()  # the header's other comment and obj_info lines, verbatim, in file order

    @property
    def degree(self) -> int:
        return int(round(np.sqrt(self.sh.shape[1]))) - 1


_END_HEADER = re.compile(rb"^end_header\r?$", re.M)


def _header_end(raw: bytes) -> int:
    """Where the end_header line starts (a comment that mentions end_header is not it); -1 without one."""
    match = _END_HEADER.search(raw)
    return match.start() if match else -1


def _comments(raw: bytes) -> tuple[dict[str, str], tuple[str, ...]]:
    """The header's "comment key=value" lines as a dict, and its other comment and obj_info lines verbatim."""
    head = raw[: max(0, _header_end(raw))].decode("ascii", errors="replace").splitlines()
    pairs = [ln[len("comment "):].split("=", 1) for ln in head if ln.startswith("comment ") and "=" in ln]
    notes = tuple(ln for ln in head if ln.startswith(("comment ", "obj_info")) and "=" not in ln)
    return {k.strip(): v.strip() for k, v in pairs}, notes


@dataclass
class _Element:
    name: str
    count: int
    props: list[tuple[str, str]] = field(default_factory=list)  # (name, numpy type code) of the scalars
    layout: list[tuple[str | None, str]] = field(default_factory=list)  # every property: (list count type, type)

    @property
    def has_list(self) -> bool:
        return any(count is not None for count, _ in self.layout)


def _header(raw: bytes) -> tuple[str, list[_Element], int]:
    """Format, every element with its properties, and the offset of the data."""
    end = _header_end(raw)
    newline = raw.find(b"\n", end) if end >= 0 else -1
    if not raw.startswith(b"ply") or newline < 0:
        raise PlyError("not a PLY file (no 'ply' magic or no end_header)")
    lines = [(ln, ln.split()) for ln in raw[:end].decode("ascii", errors="replace").splitlines()]
    fmt = next((words[1] for _, words in lines if words[:1] == ["format"] and len(words) > 1), "")
    elements: list[_Element] = []
    for ln, words in lines:
        if words[:1] == ["element"]:
            if len(words) != 3 or not words[2].isdigit():
                raise PlyError(f"malformed element line {ln!r} (element <name> <row count>)")
            elements.append(_Element(words[1], int(words[2])))
        elif words[:1] == ["property"] and elements:
            is_list = words[1:2] == ["list"]
            types = words[2:4] if is_list else words[1:2]
            if len(words) != (5 if is_list else 3):
                raise PlyError(f"malformed property line {ln!r}")
            if any(t not in _TYPES for t in types):
                raise PlyError(f"unknown property type {next(t for t in types if t not in _TYPES)!r}")
            if is_list:
                elements[-1].layout.append((_TYPES[words[2]], _TYPES[words[3]]))
            elif words[2] in {name for name, _ in elements[-1].props}:
                raise PlyError(f"property {words[2]!r} appears twice in element '{elements[-1].name}'")
            else:
                elements[-1].props.append((words[2], _TYPES[words[1]]))
                elements[-1].layout.append((None, _TYPES[words[1]]))
    return fmt, elements, newline + 1


def _tables(raw: bytes, fmt: str, elements: list[_Element], offset: int, wanted: set[str],
            path: Path) -> dict[str, np.ndarray]:
    """Structured arrays of the wanted elements (binary of either endianness, or ASCII)."""
    endian = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
    if endian is None and fmt != "ascii":
        raise PlyError(f"{path}: format {fmt!r} is not a PLY format (binary_little_endian, binary_big_endian, ascii)")
    rows = raw[offset:].decode("ascii", errors="replace").splitlines() if endian is None else None
    tables, line = {}, 0
    for e in elements:
        if wanted <= set(tables):
            break
        if e.has_list and e.name in wanted:
            raise PlyError(f"{path}: element '{e.name}' has list properties; not a Gaussian splat PLY")
        if e.has_list:  # an element before the wanted ones (faces, say): skipped
            line, offset = (line + e.count, offset) if rows is not None else (line, _skip_rows(raw, offset, e,
                                                                                                endian, path))
            continue
        dtype = np.dtype([(n, (endian or "=") + t) for n, t in e.props])
        if rows is not None:
            table = _ascii_rows(rows[line:line + e.count], e, dtype, path)
            line += e.count
        else:
            if len(raw) - offset < e.count * dtype.itemsize:
                raise PlyError(f"{path}: truncated, {len(raw) - offset} bytes of data for {e.count} "
                               f"'{e.name}' rows of {dtype.itemsize} bytes")
            table = np.frombuffer(raw, dtype, e.count, offset)
            offset += e.count * dtype.itemsize
        tables[e.name] = table
    return tables


def _skip_rows(raw: bytes, offset: int, e: _Element, endian: str, path: Path) -> int:
    """The offset after a binary element with list properties, walking each row's list lengths."""
    least = sum(np.dtype(count or kind).itemsize for count, kind in e.layout)
    if (len(raw) - offset) < e.count * least:
        raise PlyError(f"{path}: truncated, {len(raw) - offset} bytes of data for {e.count} '{e.name}' rows")
    for _ in range(e.count):
        for count, kind in e.layout:
            if count is None:
                offset += np.dtype(kind).itemsize
                continue
            if offset + np.dtype(count).itemsize > len(raw):
                raise PlyError(f"{path}: truncated inside element '{e.name}'")
            n = int(np.frombuffer(raw, endian + count, 1, offset)[0])
            offset += np.dtype(count).itemsize + n * np.dtype(kind).itemsize
    if offset > len(raw):
        raise PlyError(f"{path}: truncated inside element '{e.name}'")
    return offset


def _ascii_rows(rows: list[str], e: _Element, dtype: np.dtype, path: Path) -> np.ndarray:
    """One element's rows of an ASCII PLY as a structured array."""
    try:
        values = np.loadtxt(io.StringIO("\n".join(rows)), dtype=np.float64, ndmin=2)
    except ValueError as exc:
        raise PlyError(f"{path}: malformed ASCII element '{e.name}': {exc}") from None
    if values.shape != (e.count, len(e.props)) and e.count:
        raise PlyError(f"{path}: truncated ASCII element '{e.name}': {values.shape[0]} rows of "
                       f"{values.shape[1] if values.size else 0} values for {e.count} of {len(e.props)}")
    table = np.empty(e.count, dtype)
    for k, name in enumerate(dtype.names):
        table[name] = values[:, k] if e.count else []
    return table


def _f_rest_names(names: list[str]) -> list[str]:
    rest = sorted((n for n in names if re.fullmatch(r"f_rest_\d+", n)), key=lambda n: int(n.split("_")[2]))
    if [int(n.split("_")[2]) for n in rest] != list(range(len(rest))) or len(rest) % 3:
        raise PlyError(f"f_rest properties are not f_rest_0..f_rest_{3 * (len(rest) // 3) - 1}")
    return rest


def _known(rest: list[str]) -> set[str]:
    return set(_REQUIRED) | set(rest) | {"nx", "ny", "nz"}


def _checked(data: np.ndarray, path: Path) -> np.ndarray:
    """Opacities with infinities clamped; raises PlyError on NaN or on infinity elsewhere."""
    for name in data.dtype.names:
        col = data[name]
        if col.dtype.kind == "f" and np.isnan(col).any():
            raise PlyError(f"{path}: property '{name}' holds {int(np.isnan(col).sum())} NaN values")
        if col.dtype.kind == "f" and name != "opacity" and np.isinf(col).any():
            raise PlyError(f"{path}: property '{name}' holds {int(np.isinf(col).sum())} infinite values")
    return np.clip(data["opacity"].astype(np.float32), -OPACITY_LOGIT_LIMIT, OPACITY_LOGIT_LIMIT)


def _gaussian_rows(raw: bytes, path: Path) -> np.ndarray:
    """The per-Gaussian rows of a PLY file's bytes: its vertex element, or SuperSplat's compressed elements
    decompressed."""
    try:
        fmt, elements, offset = _header(raw)
    except PlyError as exc:
        raise PlyError(f"{path}: {exc}") from None
    names = {e.name for e in elements}
    if {"chunk", "vertex"} <= names and any(p == "packed_position" for e in elements for p, _ in e.props):
        tables = _tables(raw, fmt, elements, offset, {"chunk", "vertex", "sh"} & names, path)
        try:
            return compressed.decompress(tables["chunk"], tables["vertex"], tables.get("sh"), str(path))
        except ValueError as exc:
            raise PlyError(str(exc)) from None
    if "vertex" in names:
        return _tables(raw, fmt, elements, offset, {"vertex"}, path)["vertex"]
    raise PlyError(f"{path}: no vertex element; not a Gaussian splat PLY")


def read_ply(path: Path) -> Splats:
    """Read a 3DGS PLY: the INRIA layout (binary of either endianness, or ASCII) or SuperSplat's compressed
    layout (decompressed); raises PlyError naming the problem."""
    path = Path(path)
    if path.exists() and not path.is_file():  # read_bytes would wait forever on a FIFO
        raise PlyError(f"{path}: not a regular file (a folder, a FIFO or a device)")
    raw = path.read_bytes()
    data = _gaussian_rows(raw, path)
    names = list(data.dtype.names)
    count = len(data)
    missing = [n for n in _REQUIRED if n not in names]
    if missing:
        raise PlyError(f"{path}: not a Gaussian splat PLY, missing {missing} (a plain point cloud?)")
    rest = _f_rest_names(names)
    normals = {"nx", "ny", "nz"} & set(names)
    if 0 < len(normals) < 3:
        raise PlyError(f"{path}: normals need all of nx, ny, nz, not only {sorted(normals)}")
    k = 1 + len(rest) // 3
    if round(np.sqrt(k)) ** 2 != k:
        raise PlyError(f"{path}: {len(rest)} f_rest properties do not make a spherical-harmonic degree")
    sh = np.zeros((count, k, 3), np.float32)
    for c in range(3):
        sh[:, 0, c] = data[f"f_dc_{c}"]
        for j in range(k - 1):
            sh[:, 1 + j, c] = data[rest[c * (k - 1) + j]]

    def cols(keys: list[str]) -> np.ndarray:
        return np.stack([data[n].astype(np.float32) for n in keys], axis=1)

    comments, notes = _comments(raw)
    return Splats(means=cols(["x", "y", "z"]), quats=cols([f"rot_{i}" for i in range(4)]),
                  log_scales=cols([f"scale_{i}" for i in range(3)]), opacity_logits=_checked(data, path), sh=sh,
                  normals=cols(["nx", "ny", "nz"]) if "nx" in names else None,
                  extras={n: data[n].astype(data[n].dtype.newbyteorder("=")) for n in names
                          if n not in _known(rest)}, comments=comments, notes=notes)


_PLY_TYPE = {"f4": "float", "f8": "double", "i4": "int", "u4": "uint", "i2": "short", "u2": "ushort",
             "i1": "char", "u1": "uchar"}


def write_ply(splats: Splats, path: Path) -> None:
    """Write splats in the INRIA layout (float32; normals only when the splats have them), extras after, the
    header's notes and then its key=value comments after the format line (where plyfile puts them), atomically."""
    n, k = len(splats.means), splats.sh.shape[1]
    columns = {"x": splats.means[:, 0], "y": splats.means[:, 1], "z": splats.means[:, 2]}
    if splats.normals is not None:
        columns.update({"nx": splats.normals[:, 0], "ny": splats.normals[:, 1], "nz": splats.normals[:, 2]})
    columns.update({f"f_dc_{c}": splats.sh[:, 0, c] for c in range(3)})
    columns.update({f"f_rest_{c * (k - 1) + j}": splats.sh[:, 1 + j, c] for c in range(3) for j in range(k - 1)})
    columns["opacity"] = splats.opacity_logits
    columns.update({f"scale_{i}": splats.log_scales[:, i] for i in range(3)})
    columns.update({f"rot_{i}": splats.quats[:, i] for i in range(4)})
    types = {name: "<f4" for name in columns}
    for name, values in splats.extras.items():
        types[name] = "<" + np.asarray(values).dtype.str[1:]
        columns[name] = values
    dtype = np.dtype([(name, t) for name, t in types.items()])
    data = np.empty(n, dtype)
    for name in dtype.names:
        data[name] = columns[name]
    header = ["ply", "format binary_little_endian 1.0", *splats.notes]
    header += [f"comment {key}={value}" for key, value in sorted(splats.comments.items())]
    header += [f"element vertex {n}"]
    header += [f"property {_PLY_TYPE[t[1:]]} {name}" for name, t in types.items()]
    buf = io.BytesIO()
    buf.write(("\n".join(header + ["end_header"]) + "\n").encode("ascii"))
    buf.write(data.tobytes())
    atomic.write_bytes(Path(path), buf.getvalue())
