import os

import numpy as np
import pytest

from pipeline.splat.ply import OPACITY_LOGIT_LIMIT, PlyError, Splats, read_ply, write_ply


def _splats(n: int = 50, degree: int = 3, extras: bool = True) -> Splats:
    rng = np.random.default_rng(0)
    k = (degree + 1) ** 2
    return Splats(means=rng.normal(size=(n, 3)).astype(np.float32), quats=rng.normal(size=(n, 4)).astype(np.float32),
                  log_scales=rng.normal(-4, 1, (n, 3)).astype(np.float32),
                  opacity_logits=rng.normal(size=n).astype(np.float32),
                  sh=rng.normal(size=(n, k, 3)).astype(np.float32), normals=np.zeros((n, 3), np.float32),
                  extras={"face_id": np.arange(n, dtype=np.int32)} if extras else {})


@pytest.mark.parametrize("degree", [0, 1, 3])
def test_round_trip_is_bit_exact(tmp_path, degree):
    s = _splats(degree=degree)
    write_ply(s, tmp_path / "a.ply")
    back = read_ply(tmp_path / "a.ply")
    for name in ("means", "quats", "log_scales", "opacity_logits", "sh", "normals"):
        np.testing.assert_array_equal(getattr(back, name), getattr(s, name))
    np.testing.assert_array_equal(back.extras["face_id"], s.extras["face_id"])
    assert back.degree == degree
    write_ply(back, tmp_path / "b.ply")
    assert (tmp_path / "a.ply").read_bytes() == (tmp_path / "b.ply").read_bytes()


def test_inria_property_order_and_channel_major_f_rest(tmp_path):
    s = _splats(n=2, extras=False)
    write_ply(s, tmp_path / "a.ply")
    header = (tmp_path / "a.ply").read_bytes().split(b"end_header")[0].decode()
    names = [line.split()[-1] for line in header.splitlines() if line.startswith("property")]
    assert names[:9] == ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"]
    assert names[9:54] == [f"f_rest_{i}" for i in range(45)] and names[54:] == ["opacity", "scale_0", "scale_1",
                                                                                  "scale_2", "rot_0", "rot_1",
                                                                                  "rot_2", "rot_3"]
    raw = np.frombuffer((tmp_path / "a.ply").read_bytes().split(b"end_header\n")[1], "<f4").reshape(2, -1)
    assert raw[0, 9 + 15] == s.sh[0, 1, 1]  # f_rest_15 is channel 1, first non-DC coefficient


def test_unknown_extra_properties_are_kept(tmp_path):
    s = _splats(n=3, extras=False)
    s.extras = {"confidence": np.array([0.5, 0.25, 1.0], np.float32), "tag": np.array([1, 2, 3], np.uint8)}
    write_ply(s, tmp_path / "a.ply")
    back = read_ply(tmp_path / "a.ply")
    assert set(back.extras) == {"confidence", "tag"} and back.extras["tag"].tolist() == [1, 2, 3]


def test_plain_point_cloud_truncation_and_bad_values_are_refused(tmp_path):
    cloud = tmp_path / "cloud.ply"
    cloud.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                      b"property float y\nproperty float z\nend_header\n" + np.zeros(3, "<f4").tobytes())
    with pytest.raises(PlyError, match="plain point cloud"):
        read_ply(cloud)
    write_ply(_splats(n=10), tmp_path / "full.ply")
    raw = (tmp_path / "full.ply").read_bytes()
    (tmp_path / "cut.ply").write_bytes(raw[:-100])
    with pytest.raises(PlyError, match="truncated"):
        read_ply(tmp_path / "cut.ply")
    bad = _splats(n=4)
    bad.means[2, 1] = np.nan
    write_ply(bad, tmp_path / "nan.ply")
    with pytest.raises(PlyError, match="'y' holds 1 NaN"):
        read_ply(tmp_path / "nan.ply")
    (tmp_path / "odd.ply").write_bytes(b"ply\nformat binary_middle_endian 1.0\nelement vertex 0\nend_header\n")
    with pytest.raises(PlyError, match="'binary_middle_endian' is not a PLY format"):
        read_ply(tmp_path / "odd.ply")


def _ascii_copy(s: Splats, path) -> None:
    """s as an ASCII PLY with the INRIA properties (and a face element after the vertices)."""
    write_ply(s, path.with_suffix(".bin.ply"))
    head, body = path.with_suffix(".bin.ply").read_bytes().split(b"end_header\n")
    rows = np.frombuffer(body, np.dtype(
        [(ln.split()[2], "<f4") for ln in head.decode().splitlines() if ln.startswith("property")]))
    text = "\n".join(" ".join(f"{float(v):.9g}" for v in row) for row in rows.tolist())
    path.write_text(head.decode().replace("binary_little_endian", "ascii")
                    + "element face 1\nproperty list uchar int vertex_indices\nend_header\n" + text + "\n3 0 1 2\n")


def test_ascii_files_read_as_their_binary_twins(tmp_path):
    s = _splats(n=6, extras=False)
    _ascii_copy(s, tmp_path / "a.ply")
    back, twin = read_ply(tmp_path / "a.ply"), read_ply(tmp_path / "a.bin.ply")
    for name in ("means", "quats", "log_scales", "opacity_logits", "sh"):
        np.testing.assert_array_equal(getattr(back, name), getattr(twin, name))
    text = (tmp_path / "a.ply").read_text().splitlines()
    (tmp_path / "short.ply").write_text("\n".join(text[:-3]) + "\n")
    with pytest.raises(PlyError, match="truncated ASCII element 'vertex'"):
        read_ply(tmp_path / "short.ply")


def test_elements_before_the_vertices_are_skipped(tmp_path):
    s = _splats(n=5, extras=False)
    write_ply(s, tmp_path / "a.ply")
    head, body = (tmp_path / "a.ply").read_bytes().split(b"end_header\n")
    head = head.replace(b"element vertex", b"element camera 2\nproperty double fx\nproperty uchar id\nelement vertex")
    camera = np.array([(500.0, 1), (510.0, 2)], [("fx", "<f8"), ("id", "u1")]).tobytes()
    (tmp_path / "b.ply").write_bytes(head + b"end_header\n" + camera + body)
    np.testing.assert_array_equal(read_ply(tmp_path / "b.ply").sh, s.sh)


def test_infinite_opacities_are_clamped(tmp_path):
    s = _splats(n=3)
    s.opacity_logits = np.array([np.inf, -np.inf, 0.5], np.float32)
    write_ply(s, tmp_path / "inf.ply")
    np.testing.assert_array_equal(read_ply(tmp_path / "inf.ply").opacity_logits,
                                  [OPACITY_LOGIT_LIMIT, -OPACITY_LOGIT_LIMIT, 0.5])


def test_big_endian_files_read(tmp_path):
    s = _splats(n=5, extras=False)
    write_ply(s, tmp_path / "le.ply")
    head, body = (tmp_path / "le.ply").read_bytes().split(b"end_header\n")
    swapped = np.frombuffer(body, "<f4").astype(">f4").tobytes()
    (tmp_path / "be.ply").write_bytes(head.replace(b"binary_little_endian", b"binary_big_endian")
                                      + b"end_header\n" + swapped)
    np.testing.assert_array_equal(read_ply(tmp_path / "be.ply").means, s.means)


def test_crlf_headers_and_comments_are_read(tmp_path):
    s = _splats(n=4, extras=False)
    write_ply(s, tmp_path / "a.ply")
    head, body = (tmp_path / "a.ply").read_bytes().split(b"end_header\n")
    head = head.replace(b"\n", b"\r\n").replace(b"ply\r\n", b"ply\r\ncomment made by another tool\r\n", 1)
    (tmp_path / "crlf.ply").write_bytes(head + b"end_header\r\n" + body)
    np.testing.assert_array_equal(read_ply(tmp_path / "crlf.ply").sh, s.sh)


def test_key_value_comments_round_trip(tmp_path):
    s = _splats(n=3)
    s.comments = {"hand_asset_sha256": "ab12", "bound_to": "open hand"}
    write_ply(s, tmp_path / "a.ply")
    assert read_ply(tmp_path / "a.ply").comments == s.comments


FACES_HEAD = b"element face 2\nproperty uchar flag\nproperty list uchar int vertex_indices\nelement vertex"


def test_a_binary_list_element_before_the_vertices_is_skipped(tmp_path):
    s = _splats(n=5, extras=False)
    write_ply(s, tmp_path / "a.ply")
    head, body = (tmp_path / "a.ply").read_bytes().split(b"end_header\n")
    faces = bytes([1, 3]) + np.arange(3, dtype="<i4").tobytes() + bytes([0, 4]) + np.arange(4, dtype="<i4").tobytes()
    (tmp_path / "b.ply").write_bytes(head.replace(b"element vertex", FACES_HEAD) + b"end_header\n" + faces + body)
    np.testing.assert_array_equal(read_ply(tmp_path / "b.ply").sh, s.sh)
    (tmp_path / "c.ply").write_bytes(head.replace(b"element vertex", FACES_HEAD) + b"end_header\n" + faces[:9])
    with pytest.raises(PlyError, match="truncated"):
        read_ply(tmp_path / "c.ply")


def test_an_ascii_list_element_before_the_vertices_is_skipped(tmp_path):
    s = _splats(n=5, extras=False)
    _ascii_copy(s, tmp_path / "a.ply")
    head, body = (tmp_path / "a.ply").read_bytes().split(b"end_header\n")
    head = head.replace(b"element face 1\nproperty list uchar int vertex_indices\n", b"")
    rows = body.decode().splitlines()[:-1]  # without the face row _ascii_copy puts last
    raw = head.replace(b"element vertex", FACES_HEAD) + b"end_header\n1 3 0 1 2\n0 4 0 1 2 3\n"
    (tmp_path / "b.ply").write_bytes(raw + ("\n".join(rows) + "\n").encode())
    np.testing.assert_array_equal(read_ply(tmp_path / "b.ply").sh, read_ply(tmp_path / "a.ply").sh)


def test_end_header_inside_a_comment_is_not_the_end(tmp_path):
    s = _splats(n=5, extras=False)
    write_ply(s, tmp_path / "a.ply")
    raw = (tmp_path / "a.ply").read_bytes().replace(b"format binary_little_endian 1.0\n",
                                                    b"format binary_little_endian 1.0\ncomment made before end_header "
                                                    b"was written\n", 1)
    (tmp_path / "b.ply").write_bytes(raw)
    np.testing.assert_array_equal(read_ply(tmp_path / "b.ply").sh, s.sh)


def _inria_file(n: int, names: list[str], notes: bytes = b"") -> bytes:
    """An INRIA-layout binary PLY as plyfile writes it (its comments right after the format line)."""
    rng = np.random.default_rng(3)
    head = b"ply\nformat binary_little_endian 1.0\n" + notes + f"element vertex {n}\n".encode()
    head += b"".join(f"property float {name}\n".encode() for name in names) + b"end_header\n"
    return head + rng.normal(size=(n, len(names))).astype("<f4").tobytes()


SH0_NAMES = ["x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2", "rot_0",
             "rot_1", "rot_2", "rot_3"]


@pytest.mark.parametrize("names", [SH0_NAMES, SH0_NAMES[:3] + ["nx", "ny", "nz"] + SH0_NAMES[3:6]
                                   + [f"f_rest_{i}" for i in range(9)] + SH0_NAMES[6:]])
def test_an_inria_layout_file_read_and_written_back_is_byte_identical(tmp_path, names):
    raw = _inria_file(7, names, b"comment Generated by another tool\nobj_info licence CC-BY-4.0\n"
                                b"comment source=scan 3\n")
    (tmp_path / "in.ply").write_bytes(raw)
    splats = read_ply(tmp_path / "in.ply")
    assert (splats.normals is None) == ("nx" not in names) and splats.comments == {"source": "scan 3"}
    write_ply(splats, tmp_path / "out.ply")
    assert (tmp_path / "out.ply").read_bytes() == raw


def test_a_file_that_is_not_a_ply_is_named(tmp_path):
    (tmp_path / "notes.ply").write_text("hello")
    with pytest.raises(PlyError, match=r"notes\.ply: not a PLY file"):
        read_ply(tmp_path / "notes.ply")


@pytest.mark.parametrize(("old", "new", "message"), [
    (b"element vertex 3", b"element vertex -1", "malformed element line 'element vertex -1'"),
    (b"element vertex 3", b"element vertex abc", "malformed element line"),
    (b"element vertex 3", b"element vertex 3.0", "malformed element line"),
    (b"element vertex 3", b"element vertex", "malformed element line"),
    (b"property float y\n", b"property float x\n", "property 'x' appears twice in element 'vertex'"),
    (b"property float ny\n", b"property float ky\n", r"normals need all of nx, ny, nz, not only \['nx', 'nz'\]"),
])
def test_a_malformed_header_is_named(tmp_path, old, new, message):
    write_ply(_splats(n=3), tmp_path / "good.ply")
    raw = (tmp_path / "good.ply").read_bytes()
    assert old in raw
    (tmp_path / "bad.ply").write_bytes(raw.replace(old, new, 1))
    with pytest.raises(PlyError, match=rf"bad\.ply: {message}"):
        read_ply(tmp_path / "bad.ply")


def test_a_fifo_or_a_folder_is_refused_without_waiting(tmp_path):
    os.mkfifo(tmp_path / "pipe.ply")  # opening it for reading would block until a writer came
    (tmp_path / "folder.ply").mkdir()
    for name in ("pipe.ply", "folder.ply"):
        with pytest.raises(PlyError, match=rf"{name.replace('.', '[.]')}: not a regular file"):
            read_ply(tmp_path / name)
