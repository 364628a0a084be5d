import struct
import zlib

import numpy as np
import pytest
import trimesh
from PIL import Image

from pipeline.core import meshes
from pipeline.objects.catalog import generate_object


def _textured_trimesh() -> trimesh.Trimesh:
    mesh, image = generate_object("cylinder_001", 0, 16)
    visual = trimesh.visual.TextureVisuals(uv=mesh.uv, image=Image.fromarray(image))
    return trimesh.Trimesh(mesh.vertices, mesh.faces, visual=visual, process=False)


def test_glb_with_embedded_texture(tmp_path):
    path = tmp_path / "thing.glb"
    _textured_trimesh().export(path)
    info = meshes.load_mesh(path, "thing")
    assert info.textured and info.texture_path is None and len(info.faces) > 100
    assert 0 < info.base_color.min() and info.base_color.max() < 1


def test_ply_with_vertex_colours(tmp_path):
    tm = trimesh.creation.icosphere(subdivisions=2, radius=0.04)
    tm.visual.vertex_colors = np.tile([200, 40, 40, 255], (len(tm.vertices), 1))
    path = tmp_path / "ball.ply"
    tm.export(path)
    info = meshes.load_mesh(path, "ball")
    assert not info.textured and info.watertight
    np.testing.assert_allclose(info.base_color, [200 / 255, 40 / 255, 40 / 255], atol=1e-6)


def test_untextured_mesh_gets_the_documented_fallback_colour(tmp_path):
    path = tmp_path / "plain.obj"
    trimesh.creation.box((0.05, 0.06, 0.07)).export(path)
    info = meshes.load_mesh(path, "plain")
    assert not info.textured
    np.testing.assert_allclose(info.base_color, meshes.fallback_color("plain"))


def test_decompression_bomb_texture_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "big.png"
    Image.new("RGB", (64, 64)).save(path)
    monkeypatch.setattr(meshes, "MAX_TEXTURE_PIXELS", 1000)
    with pytest.raises(meshes.MeshError, match="pixel limit"):
        meshes.texture_mean(path)


@pytest.mark.parametrize("extents,units,expected", [([0.1, 0.2], "auto", 1.0), ([12.0, 25.0, 8.0], "auto", 0.01),
                                                    ([120.0, 250.0], "auto", 0.001), ([0.3], "mm", 0.001)])
def test_unit_detection(extents, units, expected):
    assert meshes.detect_scale(extents, units) == expected


def test_unknown_units_are_refused():
    with pytest.raises(ValueError, match="units"):
        meshes.detect_scale([1.0], "inch")


def _with_ihdr_size(data: bytes, width: int, height: int) -> bytes:
    """PNG bytes (anywhere inside data) whose header claims another size, with a valid CRC; same length."""
    at = data.index(b"IHDR")
    body = struct.pack(">II", width, height) + data[at + 12:at + 17]
    return data[:at + 4] + body + struct.pack(">I", zlib.crc32(b"IHDR" + body)) + data[at + 21:]


def test_glb_whose_embedded_texture_claims_a_huge_size_is_refused_before_decoding(tmp_path):
    path = tmp_path / "bomb.glb"
    _textured_trimesh().export(path)
    path.write_bytes(_with_ihdr_size(path.read_bytes(), 12000, 12000))
    with pytest.raises(meshes.MeshError, match="over the pixel limit"):
        meshes.load_mesh(path, "bomb")


@pytest.mark.parametrize("statement, name", [("tex.png", "tex.png"), ("-s 1 1 1 tex.png", "tex.png"),
                                             ("-s 2 tex.png", "tex.png"), ("-o 0.5 0.5 -bm 0.2 my tex.png",
                                                                           "my tex.png"), ("-clamp on t.png", "t.png")])
def test_mtl_texture_options_are_skipped(statement, name):
    assert meshes.map_file_name(statement) == name


def _obj_with_mtl(folder, mtllib: str, map_kd: str):
    mesh, image = generate_object("box_000", 0, 16)
    from pipeline.objects.export import write_textured_obj

    path = write_textured_obj(folder, "box", mesh, image)
    text = path.read_text().replace("mtllib box.mtl", f"mtllib {mtllib}")
    path.write_text(text)
    (folder / "box.mtl").write_text(f"newmtl material0\nKd 1 1 1\nmap_Kd {map_kd}\n")
    return path


def test_mtl_options_before_the_texture_name_are_legal(tmp_path):
    info = meshes.load_mesh(_obj_with_mtl(tmp_path, "box.mtl", "-s 1 1 1 box.png"), "box")
    assert info.textured and info.texture_path.name == "box.png"


@pytest.mark.parametrize("mtllib, map_kd", [("/etc/passwd", "box.png"), ("../box.mtl", "box.png"),
                                            ("box.mtl", "../../outside/secret.png"), ("box.mtl", "/etc/hostname")])
def test_material_files_outside_the_objects_folder_are_refused(tmp_path, mtllib, map_kd):
    folder = tmp_path / "obj"
    with pytest.raises(meshes.MeshError, match="lies outside the object's folder"):
        meshes.load_mesh(_obj_with_mtl(folder, mtllib, map_kd), "box")


def test_ply_texture_files_outside_the_objects_folder_are_refused(tmp_path):
    path = tmp_path / "obj" / "ball.ply"
    path.parent.mkdir()
    trimesh.creation.icosphere(subdivisions=1, radius=0.04).export(path)
    head, body = path.read_bytes().split(b"end_header\n", 1)
    path.write_bytes(head + b"comment TextureFile ../secret.png\nend_header\n" + body)
    with pytest.raises(meshes.MeshError, match="texture '../secret.png' named in ball.ply lies outside"):
        meshes.load_mesh(path, "ball")
