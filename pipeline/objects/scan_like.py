"""Meshes that look like real scans of an object: dense, noisy, open where the scanner could not see (the base it
stood on, a few holes), made from a generated object so that benchmarks and tests can hold them."""

from __future__ import annotations

import numpy as np
import trimesh

from pipeline.objects.catalog import generate_object

SCAN_EDGE_M = 0.004  # scans are dense: edges about 4 mm


def clean_surface(object_id: str, seed: int) -> trimesh.Trimesh:
    """The generated object's mesh with its vertices merged across UV seams: the closed surface scans start from."""
    uv = generate_object(object_id, seed, 16)[0]
    mesh = trimesh.Trimesh(uv.vertices, uv.faces, process=False)
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    return mesh


def scan_like(object_id: str, seed: int, noise_m: float = 0.0005, holes: int = 3,
              hole_radius_m: float = 0.006) -> trimesh.Trimesh:
    """The generated object object_id remeshed to scan density, its vertices moved along their normals by
    Gaussian noise of noise_m, its base (faces facing down within 5 mm of the bottom) removed and holes holes of
    hole_radius_m punched at random surface points: not watertight, as scans are."""
    rng = np.random.default_rng([seed, 7])
    mesh = clean_surface(object_id, seed)
    vertices, faces = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, SCAN_EDGE_M, max_iter=6)
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    mesh.vertices += mesh.vertex_normals * rng.normal(0.0, noise_m, (len(mesh.vertices), 1))
    centres, normals = mesh.triangles_center, mesh.face_normals
    drop = (normals[:, 2] < -0.9) & (centres[:, 2] < mesh.bounds[0, 2] + 0.005)
    for point in mesh.sample(holes, seed=int(rng.integers(2**31))):
        drop |= np.linalg.norm(centres - point, axis=1) < hole_radius_m
    mesh.update_faces(~drop)
    mesh.remove_unreferenced_vertices()
    return mesh
