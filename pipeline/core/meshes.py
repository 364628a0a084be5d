"""Loading textured meshes (OBJ + MTL + PNG, GLB, PLY) with trimesh, and checking them."""

from __future__ import annotations

import colorsys
import hashlib
import io
import json
import re
import struct
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

from pipeline.core import ids

MESH_SUFFIXES = (".obj", ".glb", ".gltf", ".ply", ".stl", ".off")
MAX_TEXTURE_PIXELS = 8192 * 8192  # larger images are refused as decompression bombs


class MeshError(ValueError):
    """A mesh file that cannot be used, with the reason."""


@dataclass(frozen=True)
class MeshInfo:
    """What ingest records about one mesh file (vertices in file units)."""

    vertices: np.ndarray  # [V, 3]
    faces: np.ndarray  # [F, 3]
    texture_path: Path | None
    textured: bool
    base_color: np.ndarray  # [3] sRGB in [0, 1]
    watertight: bool
    sha256: str
    mesh: trimesh.Trimesh  # as loaded, with its visuals (texture or colours)
    closed: trimesh.Trimesh  # vertices at equal positions merged across UV seams: the closed surface


def fallback_color(object_id: str) -> np.ndarray:
    """Documented appearance of untextured meshes: a muted colour whose hue comes from the id's hash."""
    hue = (ids.stable_hash(object_id) >> 32) / 0xFFFFFFFF
    return np.array(colorsys.hsv_to_rgb(hue, 0.35, 0.8))


# Options of an MTL texture statement and how many values each takes (-o, -s and -t take one to three numbers).
_MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1, "-texres": 1,
                "-bm": 1, "-mm": 2, "-o": 3, "-s": 3, "-t": 3}


def map_file_name(statement: str) -> str:
    """The file name of an MTL texture statement's arguments ('-s 1 1 1 wood.png' -> 'wood.png')."""
    tokens, i = statement.split(), 0
    while i < len(tokens) and tokens[i].lower() in _MAP_OPTIONS:
        most, i = _MAP_OPTIONS[tokens[i].lower()], i + 1
        if most == 3:
            taken = 0
            while taken < 3 and i < len(tokens) - 1 and re.fullmatch(r"[-+]?[\d.]+(e[-+]?\d+)?", tokens[i], re.I):
                i, taken = i + 1, taken + 1
        else:
            i += most
    return " ".join(tokens[i:])


def _inside(folder: Path, base: Path, name: str, label: str) -> Path:
    """base/name as a regular file inside folder; raises MeshError (label first) when it is missing or outside."""
    path = base / name.replace("\\", "/")
    if not path.resolve().is_relative_to(folder.resolve()):
        raise MeshError(f"{label} lies outside the object's folder")
    if not path.is_file():
        raise MeshError(f"{label} is missing")
    return path


def _mtl_textures(obj_path: Path) -> list[Path]:
    """Diffuse texture files named by the OBJ's material libraries, inside the OBJ's folder; raises MeshError
    if one is missing or lies outside."""
    text = obj_path.read_text(errors="replace")
    folder, textures = obj_path.parent, []
    for lib in re.findall(r"^\s*mtllib\s+(.+?)\s*$", text, flags=re.M):
        mtl = _inside(folder, folder, lib, f"material library '{lib}'")
        for statement in re.findall(r"^\s*map_Kd\s+(.+?)\s*$", mtl.read_text(errors="replace"), flags=re.M):
            name = map_file_name(statement)
            textures.append(_inside(folder, mtl.parent, name, f"texture '{name}' named in {mtl.name}"))
    return textures


def texture_mean(path: Path) -> np.ndarray:
    """Mean colour [3] of an image, refusing undecodable files and decompression bombs."""
    try:
        with Image.open(path) as img:
            if img.width * img.height > MAX_TEXTURE_PIXELS:
                raise MeshError(f"texture {path.name} is {img.width}x{img.height}, over the pixel limit")
            img.draft("RGB", (256, 256))
            small = img.convert("RGB").resize((64, 64))
    except (OSError, Image.DecompressionBombError, SyntaxError) as exc:
        raise MeshError(f"texture {path.name} cannot be decoded: {exc}") from None
    return np.asarray(small, dtype=np.float64).reshape(-1, 3).mean(axis=0) / 255.0


def _image_size(data: bytes | Path) -> tuple[int, int]:
    """(width, height) from an image's header alone; (0, 0) when it is not an image PIL knows."""
    before = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = None  # the size is all that is read here; the caller compares it with the cap
    try:
        with Image.open(io.BytesIO(data) if isinstance(data, bytes) else data) as img:
            return img.size
    except (OSError, SyntaxError, ValueError):
        return (0, 0)
    finally:
        Image.MAX_IMAGE_PIXELS = before


def _gltf_images(path: Path) -> list[tuple[str, bytes | Path]]:
    """(name, header bytes or file) of every image a .glb or .gltf file holds or names, files inside its folder."""
    raw = path.read_bytes()
    binary = b""
    if raw[:4] == b"glTF":
        size = struct.unpack_from("<I", raw, 12)[0]
        header, binary = json.loads(raw[20:20 + size]), raw[28 + size:]
    else:
        header = json.loads(raw)
    views, images = header.get("bufferViews", []), []
    for i, img in enumerate(header.get("images", [])):
        if "bufferView" in img:
            view = views[img["bufferView"]]
            start = view.get("byteOffset", 0)
            images.append((f"image {i}", binary[start:start + min(view["byteLength"], 1 << 16)]))
        elif not str(img.get("uri", "")).startswith("data:"):
            images.append((f"image {i}", _inside(path.parent, path.parent, str(img["uri"]), f"image '{img['uri']}'")))
    for buf in header.get("buffers", []):
        if "uri" in buf and not str(buf["uri"]).startswith("data:"):
            _inside(path.parent, path.parent, str(buf["uri"]), f"buffer '{buf['uri']}'")
    return images


def _check_embedded_textures(path: Path) -> None:
    """Refuse a glTF whose images exceed MAX_TEXTURE_PIXELS or whose files lie outside its folder (MeshError)."""
    try:
        images = _gltf_images(path)
    except MeshError:
        raise
    except (ValueError, KeyError, IndexError, TypeError, struct.error):
        return  # not valid glTF: trimesh names the problem
    for name, data in images:
        width, height = _image_size(data)
        if width * height > MAX_TEXTURE_PIXELS:
            raise MeshError(f"embedded texture ({name}) is {width}x{height}, over the pixel limit")


@contextmanager
def _pixel_cap() -> Iterator[None]:
    """Within: PIL refuses every image over MAX_TEXTURE_PIXELS from its header, before decoding it (trimesh
    then loads the mesh without that texture; the checks before loading name it)."""
    before = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = MAX_TEXTURE_PIXELS
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            yield
    finally:
        Image.MAX_IMAGE_PIXELS = before


def _ply_source(path: Path) -> io.BytesIO:
    """A PLY file for trimesh, its header's comments holding 'end_header' dropped (trimesh ends the header at the
    first such bytes); a TextureFile outside the object's folder raises MeshError."""
    data, kept, offset = path.read_bytes(), [], 0
    for line in io.BytesIO(data):
        offset += len(line)
        if line.strip() == b"end_header":
            return io.BytesIO(b"".join(kept) + line + data[offset:])
        text = line.decode("latin1")
        if "texturefile" in text.lower():
            name = text[text.lower().index("texturefile") + 11:].strip()
            _inside(path.parent, path.parent, name, f"texture {name!r} named in {path.name}")
        if not (text.split(maxsplit=1)[:1] == ["comment"] and "end_header" in text):
            kept.append(line)
    return io.BytesIO(data)


def _as_mesh(path: Path) -> trimesh.Trimesh:
    ply = path.suffix.lower() == ".ply"
    source = _ply_source(path) if ply else path
    try:
        with _pixel_cap():
            loaded = trimesh.load(source, file_type="ply" if ply else None,
                                  resolver=trimesh.resolvers.FilePathResolver(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for broken files
        raise MeshError(f"unreadable mesh: {type(exc).__name__}: {exc}".splitlines()[0]) from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError("file holds no triangle mesh")
    return loaded


def _check_geometry(vertices: np.ndarray, faces: np.ndarray) -> None:
    if len(faces) == 0 or len(vertices) < 3:
        raise MeshError("mesh has no faces (empty file, or nothing in it could be read)")
    if not np.isfinite(vertices).all():
        raise MeshError("mesh has NaN or infinite vertex coordinates")
    if np.ptp(vertices, axis=0).min() <= 0:
        raise MeshError("mesh is degenerate (zero extent along an axis)")


def uv_texture(mesh: trimesh.Trimesh) -> tuple[np.ndarray, Image.Image] | None:
    """(UV per vertex [V, 2], texture image) of a loaded mesh, simple or PBR material; None if untextured."""
    uv = getattr(mesh.visual, "uv", None)
    material = getattr(mesh.visual, "material", None)
    image = getattr(material, "image", None) or getattr(material, "baseColorTexture", None)
    if uv is None or image is None or len(uv) != len(mesh.vertices):
        return None
    return np.asarray(uv, np.float64), image


def _appearance(mesh: trimesh.Trimesh, textures: list[Path], texture_colors: list[np.ndarray],
                object_id: str) -> tuple[bool, np.ndarray]:
    """(textured, base colour [3]) from an MTL texture, an embedded texture, vertex colours or the fallback."""
    uv = getattr(mesh.visual, "uv", None)
    if textures:
        if uv is None or len(uv) != len(mesh.vertices):
            raise MeshError(f"texture {textures[0].name} is given but the mesh has no UV coordinates")
        return True, texture_colors[0]
    embedded = uv_texture(mesh)
    if embedded is not None:
        return True, np.asarray(embedded[1].convert("RGB").resize((64, 64)), np.float64).reshape(-1, 3).mean(0) / 255
    if mesh.visual.kind == "vertex":
        return False, np.asarray(mesh.visual.vertex_colors, np.float64)[:, :3].mean(axis=0) / 255
    return False, fallback_color(object_id)


def load_mesh(path: Path, object_id: str) -> MeshInfo:
    """Load and check one mesh file; raises MeshError naming the problem."""
    path = Path(path)
    textures = _mtl_textures(path) if path.suffix.lower() == ".obj" else []
    colors = [texture_mean(t) for t in textures]  # undecodable images are named before trimesh drops them
    if path.suffix.lower() in (".glb", ".gltf"):
        _check_embedded_textures(path)
    mesh = _as_mesh(path)
    vertices, faces = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    _check_geometry(vertices, faces)
    textured, color = _appearance(mesh, textures, colors, object_id)
    merged = trimesh.Trimesh(vertices, faces, process=False)
    merged.merge_vertices(merge_tex=True, merge_norm=True)
    return MeshInfo(vertices=vertices, faces=faces, texture_path=textures[0] if textures else None,
                    textured=textured, base_color=color, watertight=bool(merged.is_watertight),
                    sha256=hashlib.sha256(path.read_bytes()).hexdigest(), mesh=mesh, closed=merged)


def detect_scale(extents: list[float], units: str) -> float:
    """Factor from file units to metres for a collection: given ('m', 'cm', 'mm') or guessed.

    The guess uses the median largest extent of the collection's objects, since hand-sized objects
    (5-30 cm) read 0.05-0.3 in metres, 5-30 in centimetres and 50-300 in millimetres.
    """
    factors = {"m": 1.0, "cm": 0.01, "mm": 0.001}
    if units != "auto":
        if units not in factors:
            raise ValueError(f"units must be auto, m, cm or mm, not {units!r}")
        return factors[units]
    typical = float(np.median(extents)) if len(extents) else 0.0
    if typical <= 1.5:
        return 1.0
    return 0.01 if typical <= 40 else 0.001


def load_object_mesh(obj: dict, base: Path) -> trimesh.Trimesh:
    """An objects-table row's mesh with its visuals, in metres in the object's frame (scale, then offset)."""
    mesh = load_mesh(base / obj["mesh_path"], obj["object_id"]).mesh.copy()
    mesh.apply_scale(obj["scale_to_m"])
    mesh.apply_translation(-np.asarray(obj["center_offset"]))
    return mesh
