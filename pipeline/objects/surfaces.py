"""UV-mapped parametric surfaces: revolutions, swept tubes and boxes (sharp or rounded), oriented outwards."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class UVMesh:
    """A triangle mesh with one UV per vertex; seams duplicate vertices."""

    vertices: np.ndarray  # [V, 3] metres
    faces: np.ndarray  # [F, 3]
    uv: np.ndarray  # [V, 2] in [0, 1]


def _grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a row-major vertex grid; outward when rows x cols is right-handed."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    a = (r * cols + c).ravel()
    b, d, e = a + 1, a + cols, a + cols + 1
    return np.concatenate([np.stack([a, b, e], 1), np.stack([a, e, d], 1)])


def _without_degenerate(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return faces[np.linalg.norm(np.cross(b - a, c - a), axis=1) > 1e-14]


def concat(meshes: list[UVMesh]) -> UVMesh:
    """One mesh holding all the given meshes."""
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    return UVMesh(np.concatenate([m.vertices for m in meshes]),
                  np.concatenate([m.faces + o for m, o in zip(meshes, offsets, strict=True)]),
                  np.concatenate([m.uv for m in meshes]))


def revolve(profile: np.ndarray, segments: int = 48) -> UVMesh:
    """Revolution about +z of a profile [K, 2] of (radius, height) that runs with the solid on its left."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(profile, axis=0), axis=1))])
    theta = np.linspace(0.0, 2 * np.pi, segments + 1)
    shape = (len(profile), segments + 1)
    r = profile[:, :1]
    verts = np.stack([r * np.cos(theta), r * np.sin(theta), np.broadcast_to(profile[:, 1:], shape)], -1)
    uv = np.stack([np.broadcast_to(theta / (2 * np.pi), shape), np.broadcast_to((arc / arc[-1])[:, None], shape)], -1)
    verts = verts.reshape(-1, 3)
    return UVMesh(verts, _without_degenerate(verts, _grid_faces(*shape)), uv.reshape(-1, 2))


def sweep(path: np.ndarray, radius: float, segments: int = 16) -> UVMesh:
    """Closed tube of a given radius along path [K, 3], with flat end caps."""
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.cross(tangent[0], [0.0, 0.0, 1.0] if abs(tangent[0, 2]) < 0.9 else [1.0, 0.0, 0.0])
    rings, uv = [], []
    phi = np.linspace(0.0, 2 * np.pi, segments + 1)
    for k, t in enumerate(tangent):
        normal = normal - (normal @ t) * t  # parallel transport keeps the frame from twisting
        normal /= np.linalg.norm(normal)
        binormal = np.cross(t, normal)
        rings.append(path[k] + radius * (np.cos(phi)[:, None] * normal + np.sin(phi)[:, None] * binormal))
        uv.append(np.stack([np.full_like(phi, k / (len(path) - 1)), phi / (2 * np.pi)], 1))
    verts = np.concatenate(rings + [path[[0, -1]]])
    ring = np.arange(segments)
    first, last = len(verts) - 2, len(verts) - 1
    end = (len(path) - 1) * (segments + 1)
    caps = [np.stack([ring + 1, ring, np.full(segments, first)], 1),
            np.stack([end + ring, end + ring + 1, np.full(segments, last)], 1)]
    faces = np.concatenate([_grid_faces(len(path), segments + 1)] + caps)
    return UVMesh(verts, faces, np.concatenate(uv + [np.full((2, 2), 0.5)]))


def box(extents: np.ndarray, cells: int = 6) -> UVMesh:
    """Box centred at the origin; each face is a cells x cells grid mapped to one tile of a 3 x 2 atlas."""
    half = np.asarray(extents, dtype=np.float64) / 2
    meshes = []
    axes = np.eye(3)
    for k, (normal_axis, sign) in enumerate([(a, s) for a in range(3) for s in (1.0, -1.0)]):
        n = sign * axes[normal_axis]
        u_axis = axes[(normal_axis + 1) % 3] * sign
        v_axis = np.cross(n, u_axis)
        s = np.linspace(-1.0, 1.0, cells + 1)
        gv, gu = np.meshgrid(s, s, indexing="ij")
        pts = n * half + (gu[..., None] * u_axis + gv[..., None] * v_axis) * half
        tile = np.array([k % 3, k // 3]) / np.array([3.0, 2.0])
        uv = tile + np.stack([(gu + 1) / 2 / 3, (gv + 1) / 2 / 2], -1) * 0.98 + 0.002
        meshes.append(UVMesh(pts.reshape(-1, 3), _grid_faces(cells + 1, cells + 1), uv.reshape(-1, 2)))
    return concat(meshes)


def rounded_box(extents: np.ndarray, radius: float, cells: int = 12) -> UVMesh:
    """Box centred at the origin with edges and corners rounded to radius, UV-mapped as box."""
    half = np.asarray(extents, dtype=np.float64) / 2
    sharp = box(extents, cells)
    inner = np.clip(sharp.vertices, -(half - radius), half - radius)
    out = sharp.vertices - inner
    verts = inner + radius * out / np.linalg.norm(out, axis=1, keepdims=True)
    return UVMesh(verts, sharp.faces, sharp.uv)


def moved(mesh: UVMesh, offset: np.ndarray) -> UVMesh:
    """mesh translated by offset [3]."""
    return UVMesh(mesh.vertices + np.asarray(offset, dtype=np.float64), mesh.faces, mesh.uv)
