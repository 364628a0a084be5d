import numpy as np
import torch
import trimesh

from pipeline.core.rotations import quat_to_rotmat
from pipeline.splat.gaussians import Gaussians, observed_colors, quats_facing, surface_init
from pipeline.splat.ply import read_ply, write_ply


def test_quats_facing_turn_z_onto_the_normals():
    normals = np.array([[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0], [0.3, -0.4, 0.866]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    rot = quat_to_rotmat(torch.as_tensor(quats_facing(normals))).numpy()
    np.testing.assert_allclose(rot[:, :, 2], normals, atol=1e-12)


def test_surface_init_lies_on_the_mesh_with_its_vertex_colours():
    mesh = trimesh.creation.box(extents=(0.1, 0.2, 0.05))
    mesh.visual.vertex_colors = np.tile([255, 0, 0, 255], (len(mesh.vertices), 1))
    model = surface_init(mesh, 500, sh_degree=2, seed=3)
    assert len(model) == 500 and model.sh.shape == (500, 9, 3)
    dist = np.abs(trimesh.proximity.signed_distance(mesh, model.means.detach().numpy()))
    assert dist.max() < 1e-6
    rgb = 0.28209479177387814 * model.sh0[:, 0].detach() + 0.5
    torch.testing.assert_close(rgb, torch.tensor([[1.0, 0, 0]]).expand(500, 3), atol=1e-5, rtol=0)


def test_ply_round_trip_keeps_every_parameter(tmp_path):
    model = surface_init(trimesh.creation.icosphere(2, radius=0.05), 64, sh_degree=3)
    write_ply(model.to_splats(), tmp_path / "a.ply")
    back = Gaussians.from_splats(read_ply(tmp_path / "a.ply"))
    for name, value in model.named_parameters():
        torch.testing.assert_close(getattr(back, name), value, atol=0, rtol=0)


def test_observed_colours_use_only_views_that_see_the_point():
    points = np.array([[0.0, 0, 1.0], [0.0, 0, 1.5]])  # the second hides behind the first
    image = np.zeros((1, 4, 4, 3))
    image[0, 2, 2] = [0.2, 0.4, 0.6]
    depth = np.full((1, 4, 4), 1.0)
    K = np.array([[[4.0, 0, 2], [0, 4.0, 2], [0, 0, 1]]])
    colors, seen = observed_colors(points, image, depth, np.eye(4)[None], K)
    np.testing.assert_allclose(colors[0], [0.2, 0.4, 0.6])
    assert seen.tolist() == [1, 0]
