import numpy as np
import trimesh

from pipeline.grasp.surface import OPEN_MESH_VOTES, ObjectSurface, is_closed, pad_normals


def test_pad_normals_average_a_noisy_surface_but_keep_a_thin_walls_sides_apart():
    rng = np.random.default_rng(0)
    plane = trimesh.creation.box((0.1, 0.1, 0.003))  # a 3 mm wall
    for _ in range(6):  # edges under 2 mm, as a dense scan
        plane = plane.subdivide()
    plane.vertices += rng.normal(0, 0.0003, plane.vertices.shape) * [0, 0, 1]
    inner = (np.abs(plane.triangles_center[:, :2]) < 0.04).all(axis=1)  # away from the rim
    top = inner & (plane.face_normals[:, 2] > 0.5)
    raw = pad_normals(plane.triangles_center, plane.face_normals * plane.area_faces[:, None], 0.0)
    smooth = pad_normals(plane.triangles_center, plane.face_normals * plane.area_faces[:, None], 0.004)
    spread = lambda n: np.degrees(np.arccos(np.clip(n[top][:, 2], -1, 1))).mean()  # noqa: E731
    assert spread(smooth) < 0.5 * spread(raw)
    under = smooth[inner & (plane.face_normals[:, 2] < -0.5)][:, 2]  # 3 mm away: its normals are not mixed in
    assert (under < -0.5).all() and under.mean() < -0.99


def test_an_open_mesh_is_queried_by_a_majority_of_rays():
    box = trimesh.creation.box((0.1, 0.1, 0.1)).subdivide().subdivide()
    closed = ObjectSurface(box.vertices, box.faces)
    assert is_closed(box.faces) and closed.votes == 1
    base = (box.face_normals[:, 2] < -0.9)
    open_box = ObjectSurface(box.vertices, box.faces[~base])  # no bottom, as a scan of an object on a table
    assert not is_closed(box.faces[~base]) and open_box.votes == OPEN_MESH_VOTES
    inside = np.array([[0.0, 0.0, 0.0], [0.02, -0.03, 0.01], [0.03, 0.03, -0.02]])
    assert (open_box.query(inside)[0] < 0).all() and (open_box.query(inside + [0, 0, 0.2])[0] > 0).all()


def test_dense_meshes_average_over_their_nearest_faces_and_agree_with_the_exact_average(monkeypatch):
    import pipeline.grasp.surface as surface

    rng = np.random.default_rng(1)
    sphere = trimesh.creation.icosphere(5, radius=0.05)  # 20k faces, centres about 1.4 mm apart
    sphere.vertices += rng.normal(0, 0.0002, sphere.vertices.shape)
    args = sphere.triangles_center, sphere.face_normals * sphere.area_faces[:, None], 0.002
    exact = pad_normals(*args)
    monkeypatch.setattr(surface, "EXACT_PAD_FACES", 5000)  # four chunks through the nearest-faces path
    nearest = pad_normals(*args)
    assert np.degrees(np.arccos(np.clip((exact * nearest).sum(1), -1, 1))).max() < 1.0
