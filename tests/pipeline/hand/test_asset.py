import numpy as np
import pytest
import torch
import trimesh

from pipeline.hand import HandAssetError, HandLayer, anatomy
from pipeline.hand.asset import boundary_loops, wrist_cap

RENDER_POSE_SEED = 3


def _areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    v = vertices[faces]
    return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)


def test_the_sealed_hand_is_closed_and_outward_in_rest_and_grasp_poses(open_hand):
    sealed = open_hand.sealed_faces
    assert np.array_equal(sealed[:len(open_hand.faces)], open_hand.faces) and len(sealed) == len(open_hand.faces) + 14
    poses = anatomy.sample_synergy_poses(anatomy.joint_frames(open_hand.rest_joints()), 4, RENDER_POSE_SEED)
    layer = HandLayer(open_hand, flat_hand_mean=True)
    with torch.no_grad():
        posed = layer(torch.zeros(4, 3), torch.as_tensor(np.asarray(poses), dtype=torch.float32)).vertices.numpy()
    for verts in (open_hand.v_template, *posed):
        mesh = trimesh.Trimesh(verts, sealed, process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
        assert _areas(verts, sealed[len(open_hand.faces):]).min() > 1e-6  # no degenerate cap triangle (m^2)


def test_a_box_with_an_open_side_is_capped_against_its_winding():
    box = trimesh.creation.box()
    top = np.flatnonzero(box.face_normals[:, 2] > 0.5)
    faces = np.delete(box.faces, top, axis=0)
    loops = boundary_loops(faces)
    assert len(loops) == 1 and sorted(loops[0]) == sorted(set(box.faces[top].ravel()))
    closed = trimesh.Trimesh(box.vertices, np.concatenate([faces, wrist_cap(faces, box.vertices)]), process=False)
    assert closed.is_watertight and closed.is_winding_consistent and closed.volume == pytest.approx(1.0)
    assert len(wrist_cap(box.faces, box.vertices)) == 0  # a closed mesh gets no cap


def test_a_boundary_that_is_not_simple_loops_is_refused():
    bowtie = np.array([[0, 1, 2], [0, 3, 4]])  # two triangles sharing one vertex: two boundary edges leave it
    with pytest.raises(HandAssetError, match="vertex 0 starts two boundary edges"):
        boundary_loops(bowtie)
