"""Signed distance to an object's surface, with gradients, through open3d's RaycastingScene.

Measured here (benchmarks/bench_signed_distance.py): open3d answers signed distance and closest
points for a few thousand points on a 3k-face mesh in milliseconds, about two orders of magnitude
faster than trimesh's proximity queries, so the optimiser queries the exact surface every step.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d
import torch
from scipy.spatial import cKDTree
from torch import Tensor

PAD_RADIUS_M = 0.004  # a fingertip pad meets the surface over about this radius: normals are averaged over it
OPEN_MESH_VOTES = 9  # rays whose majority decides inside on a mesh that is not closed (holes, an open base)
EXACT_PAD_FACES = 50_000  # up to this many faces, pad normals average over every face within the pad's radius
PAD_NEIGHBOURS = 16  # above it, over at most this many nearest faces, a chunk of EXACT_PAD_FACES at a time


def pad_normals(centres: np.ndarray, normals: np.ndarray, radius: float) -> np.ndarray:  # [F, 3], [F, 3] area-scaled
    """Unit normals [F, 3]: each face's area-weighted mean over the faces whose centres lie within radius and that
    face its way (cos > 0.5), so a noisy scan's contact normal is the pad's, and a thin wall's two sides stay apart.
    Meshes over EXACT_PAD_FACES faces average over the PAD_NEIGHBOURS nearest of those, in chunks, so that
    memory stays bounded however dense the scan."""
    unit = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-20)
    if radius <= 0:
        return unit
    tree, total = cKDTree(centres), normals.copy()
    if len(centres) <= EXACT_PAD_FACES:
        pairs = tree.query_pairs(radius, output_type="ndarray")
        pairs = pairs[np.einsum("ij,ij->i", unit[pairs[:, 0]], unit[pairs[:, 1]]) > 0.5]
        np.add.at(total, pairs[:, 0], normals[pairs[:, 1]])
        np.add.at(total, pairs[:, 1], normals[pairs[:, 0]])
    else:
        for start in range(0, len(centres), EXACT_PAD_FACES):
            rows = slice(start, start + EXACT_PAD_FACES)
            dist, near = tree.query(centres[rows], k=PAD_NEIGHBOURS + 1, distance_upper_bound=radius)
            found = np.isfinite(dist[:, 1:])
            near = np.where(found, near[:, 1:], 0)  # the first neighbour is the face itself
            keep = found & (np.einsum("fkj,fj->fk", unit[near], unit[rows]) > 0.5)
            total[rows] += (normals[near] * keep[..., None]).sum(axis=1)
    return total / np.maximum(np.linalg.norm(total, axis=1, keepdims=True), 1e-20)


def is_closed(faces: np.ndarray) -> bool:  # [F, 3]
    """Whether every edge is shared by exactly two faces (no holes, no open seams)."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    counts = np.unique(edges, axis=0, return_counts=True)[1]
    return bool(len(counts)) and bool((counts == 2).all())


class ObjectSurface:
    """A triangle mesh (metres) to query; signed distance is negative inside (one ray's parity on a closed mesh,
    the majority of OPEN_MESH_VOTES rays on one with holes), normals are pad_normals."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, normal_radius: float = PAD_RADIUS_M) -> None:
        self.vertices = np.asarray(vertices, np.float64)
        self.faces = np.asarray(faces, np.int64)
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3d.core.Tensor(self.vertices.astype(np.float32)),
                                 o3d.core.Tensor(self.faces.astype(np.uint32)))
        a, b, c = (self.vertices[self.faces[:, i]] for i in range(3))
        self.face_normals = pad_normals((a + b + c) / 3, np.cross(b - a, c - a), normal_radius)
        self.votes = 1 if is_closed(self.faces) else OPEN_MESH_VOTES

    def query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance [N], closest surface point [N, 3] and outward unit normal there [N, 3]."""
        q = o3d.core.Tensor(np.ascontiguousarray(points, np.float32))
        hit = self.scene.compute_closest_points(q)
        closest = hit["points"].numpy().astype(np.float64)
        normal = self.face_normals[hit["primitive_ids"].numpy().astype(np.int64)]
        inside = self.scene.compute_occupancy(q, nsamples=self.votes).numpy() > 0.5
        dist = np.linalg.norm(points - closest, axis=1)
        return np.where(inside, -dist, dist), closest, normal

    def ray_hit(self, origin: np.ndarray, direction: np.ndarray) -> float:
        """Distance along a ray to the first surface hit (inf when it misses)."""
        return float(self.cast(origin[None], direction[None])[0][0])

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hit distances [N] (inf on a miss) and outward normals [N, 3] at the hits of rays [N, 3] + [N, 3]."""
        rays = o3d.core.Tensor(np.concatenate([origins, directions], axis=1).astype(np.float32))
        hit = self.scene.cast_rays(rays)
        t = hit["t_hit"].numpy().astype(np.float64)
        ids = hit["primitive_ids"].numpy().astype(np.int64)
        normals = np.where(np.isfinite(t)[:, None], self.face_normals[np.where(np.isfinite(t), ids, 0)], 0.0)
        return t, normals

    def signed_distance(self, points: Tensor) -> tuple[Tensor, Tensor]:  # [..., 3] -> [...], [..., 3]
        """Differentiable signed distance: exact value, gradient along the closest-point direction."""
        flat = points.detach().reshape(-1, 3).cpu().numpy().astype(np.float64)
        dist, closest, normal = self.query(flat)
        closest_t = torch.as_tensor(closest, dtype=points.dtype).reshape(points.shape)
        normal_t = torch.as_tensor(normal, dtype=points.dtype).reshape(points.shape)
        sign = torch.as_tensor(np.sign(dist) + (dist == 0), dtype=points.dtype).reshape(points.shape[:-1])
        offset = points - closest_t
        length = torch.sqrt((offset * offset).sum(-1) + 1e-18)
        far = length.detach() > 1e-7
        # Away from the surface the distance is |p - c| with c fixed; on it, the normal gives the slope.
        value = torch.where(far, sign * length, (offset * normal_t).sum(-1))
        return value, normal_t
