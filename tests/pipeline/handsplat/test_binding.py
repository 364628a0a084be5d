import subprocess

import numpy as np
import plyfile
import pytest
import torch

from pipeline.core.rotations import quat_to_rotmat
from pipeline.hand import HandLayer
from pipeline.handsplat.binding import face_frames, local_coordinates, pose_gaussians
from pipeline.handsplat.model import bind_to_faces, faces_of, from_splats, rest_vertices, to_splats
from pipeline.splat.ply import PlyError, read_ply, write_ply


def test_face_frames_are_rotations_with_the_normal_second(open_hand):
    verts, faces = rest_vertices(open_hand), faces_of(open_hand)
    frames = face_frames(verts, faces)
    rot = frames.rotations[0]
    torch.testing.assert_close(rot.transpose(-1, -2) @ rot, torch.eye(3).expand_as(rot), atol=1e-5, rtol=0)
    assert torch.allclose(torch.linalg.det(rot), torch.ones(len(faces)), atol=1e-5)
    v = verts[0, faces]
    normal = torch.linalg.cross(v[:, 2] - v[:, 1], v[:, 0] - v[:, 1])
    torch.testing.assert_close(rot[..., 1], normal / normal.norm(dim=-1, keepdim=True), atol=1e-5, rtol=0)
    assert (frames.scales > 0).all()


def test_posed_gaussians_stay_on_their_faces_for_random_poses(open_hand):
    model = bind_to_faces(open_hand, per_face=2, sh_degree=0)
    layer, faces = HandLayer(open_hand), faces_of(open_hand)
    g = torch.Generator().manual_seed(0)
    verts = layer(torch.randn(8, 3, generator=g), 0.5 * torch.randn(8, 45, generator=g),
                  0.5 * torch.randn(8, 10, generator=g), torch.randn(8, 3, generator=g)).vertices
    means, quats, log_scales = pose_gaussians(face_frames(verts, faces), model.face_index, model.means,
                                              model.quats, model.log_scales)
    tri = verts[:, faces[model.face_index]]  # [B, G, 3, 3]
    normal = torch.nn.functional.normalize(torch.linalg.cross(tri[:, :, 1] - tri[:, :, 0],
                                                              tri[:, :, 2] - tri[:, :, 0]), dim=-1)
    off_plane = ((means - tri[:, :, 0]) * normal).sum(-1).abs()
    assert off_plane.max() < 1e-6  # metres: the samples were on the rest faces, so they stay on the posed ones
    for b in range(len(verts)):  # each Gaussian keeps its place in its face's frame
        frames_b = face_frames(verts[b:b + 1], faces)
        torch.testing.assert_close(local_coordinates(frames_b, model.face_index, means[b]), model.means, atol=1e-4,
                                   rtol=0)
    frames = face_frames(verts[:1], faces)
    torch.testing.assert_close(quat_to_rotmat(quats[0]), frames.rotations[0, model.face_index], atol=1e-5, rtol=0)
    assert torch.allclose(log_scales[0] - model.log_scales, torch.log(frames.scales[0, model.face_index])[:, None])


def test_hand_ply_keeps_the_binding_and_checks_the_asset(open_hand, tmp_path):
    model = bind_to_faces(open_hand, per_face=1, sh_degree=1)
    write_ply(to_splats(model, open_hand), tmp_path / "hand.ply")
    back = from_splats(read_ply(tmp_path / "hand.ply"), open_hand)
    assert torch.equal(back.face_index, model.face_index)
    for name, value in model.named_parameters():
        torch.testing.assert_close(getattr(back, name), value, atol=0, rtol=0)
    splats = read_ply(tmp_path / "hand.ply")
    splats.comments["hand_asset_sha256"] = "0" * 64
    try:
        from_splats(splats, open_hand, "hand.ply")
    except PlyError as exc:
        assert "bound to hand asset 0000" in str(exc)
    else:
        raise AssertionError("a PLY bound to another asset was accepted")
    assert np.isfinite(splats.means).all()


def _rewrite_without_comments(src, dst, shift_x: float = 0.0) -> None:
    """The PLY as a third-party tool writes it back: plyfile, header comments dropped, properties kept."""
    data = plyfile.PlyData.read(str(src))
    vertex = data["vertex"].data.copy()
    vertex["x"] += np.float32(shift_x)
    plyfile.PlyData([plyfile.PlyElement.describe(vertex, "vertex")], text=False, comments=[],
                    obj_info=[]).write(str(dst))


def test_a_hand_ply_whose_comments_a_tool_dropped_still_loads_with_its_binding(open_hand, tmp_path):
    model = bind_to_faces(open_hand, per_face=1, sh_degree=1)
    write_ply(to_splats(model, open_hand), tmp_path / "hand.ply")
    _rewrite_without_comments(tmp_path / "hand.ply", tmp_path / "tool.ply")
    splats = read_ply(tmp_path / "tool.ply")
    assert "hand_asset_sha256" not in splats.comments
    back = from_splats(splats, open_hand, "tool.ply")
    assert torch.equal(back.face_index, model.face_index)
    for name, value in model.named_parameters():
        torch.testing.assert_close(getattr(back, name), value, atol=0, rtol=0)


def test_without_its_checksum_a_hand_ply_of_another_asset_is_refused_by_its_geometry(open_hand, tmp_path):
    write_ply(to_splats(bind_to_faces(open_hand, per_face=1, sh_degree=0), open_hand), tmp_path / "hand.ply")
    _rewrite_without_comments(tmp_path / "hand.ply", tmp_path / "moved.ply", shift_x=1e-3)
    with pytest.raises(PlyError, match=r"moved\.ply: its Gaussians lie up to 1 mm from where their face binding"):
        from_splats(read_ply(tmp_path / "moved.ply"), open_hand, "moved.ply")


def test_a_hand_ply_converted_by_splat_transform_loads_with_its_binding(open_hand, tmp_path, splat_transform):
    model = bind_to_faces(open_hand, per_face=1, sh_degree=1)
    write_ply(to_splats(model, open_hand), tmp_path / "hand.ply")
    subprocess.run([str(splat_transform), "-w", str(tmp_path / "hand.ply"), str(tmp_path / "converted.ply")],
                   check=True, timeout=120, capture_output=True)
    back = from_splats(read_ply(tmp_path / "converted.ply"), open_hand, "converted.ply")
    assert torch.equal(back.face_index, model.face_index)
    for name, value in model.named_parameters():
        torch.testing.assert_close(getattr(back, name), value, atol=0, rtol=0)
