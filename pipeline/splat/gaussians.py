"""A trainable set of 3D Gaussians: parameters as optimised, PLY conversion, and surface initialisation."""

from __future__ import annotations

import math

import numpy as np
import torch
import trimesh
from torch import Tensor

from pipeline.splat.constants import SH_C0
from pipeline.splat.ply import Splats

NAMES = ("means", "quats", "log_scales", "opacity_logits", "sh0", "shN")


class Gaussians(torch.nn.Module):
    """Gaussian parameters: means [N, 3], quats [N, 4], log_scales [N, 3], opacity_logits [N],
    sh0 [N, 1, 3] and shN [N, K - 1, 3] (split as gsplat does, for their learning rates); face_index [N]
    (a buffer, not trained) when the Gaussians are bound to mesh faces and the others are face-local."""

    def __init__(self, face_index: Tensor | None = None, **tensors: Tensor) -> None:
        super().__init__()
        for name in NAMES:
            self.register_parameter(name, torch.nn.Parameter(tensors[name].detach().clone().contiguous()))
        self.register_buffer("face_index", None if face_index is None else torch.as_tensor(face_index).long())

    def __len__(self) -> int:
        return self.means.shape[0]

    @property
    def sh(self) -> Tensor:  # [N, K, 3]
        return torch.cat([self.sh0, self.shN], 1)

    def set_colors(self, rgb: np.ndarray, where: np.ndarray) -> None:
        """Give the Gaussians in where [N] (bool) the view-independent colour rgb [where.sum(), 3] in [0, 1]."""
        sh0 = self.sh0.data.clone()
        sh0[torch.as_tensor(where), 0] = torch.as_tensor((rgb - 0.5) / SH_C0, dtype=torch.float32)
        self.sh0.data = sh0

    def to_splats(self) -> Splats:
        """The PLY-ready arrays (activations not applied)."""
        n = len(self)
        arr = lambda t: t.detach().cpu().numpy().astype(np.float32)  # noqa: E731
        return Splats(means=arr(self.means), quats=arr(self.quats), log_scales=arr(self.log_scales),
                      opacity_logits=arr(self.opacity_logits), sh=arr(self.sh), normals=np.zeros((n, 3), np.float32))

    @classmethod
    def from_splats(cls, splats: Splats) -> "Gaussians":
        """Parameters from a PLY's arrays."""
        t = lambda a: torch.as_tensor(np.asarray(a, np.float32))  # noqa: E731
        sh = t(splats.sh)
        return cls(means=t(splats.means), quats=t(splats.quats), log_scales=t(splats.log_scales),
                   opacity_logits=t(splats.opacity_logits), sh0=sh[:, :1], shN=sh[:, 1:])


def surface_init(mesh: trimesh.Trimesh, count: int, sh_degree: int, opacity: float = 0.5, seed: int = 0) -> Gaussians:
    """count flat Gaussians on the mesh surface, facing its normals, coloured by its texture or vertex colours."""
    points, faces, rgb = _surface_samples(mesh, count, seed)
    spacing = math.sqrt(mesh.area / count)
    normals = mesh.face_normals[faces]
    k = (sh_degree + 1) ** 2
    sh0 = torch.as_tensor((rgb - 0.5) / SH_C0, dtype=torch.float32)[:, None]
    log_scales = np.log(np.array([spacing, spacing, 0.2 * spacing]))
    return Gaussians(means=torch.as_tensor(points, dtype=torch.float32),
                     quats=torch.as_tensor(quats_facing(normals), dtype=torch.float32),
                     log_scales=torch.as_tensor(np.tile(log_scales, (count, 1)), dtype=torch.float32),
                     opacity_logits=torch.full((count,), math.log(opacity / (1 - opacity))), sh0=sh0,
                     shN=torch.zeros(count, k - 1, 3))


def _surface_samples(mesh: trimesh.Trimesh, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface points [N, 3], their faces [N] and RGB in [0, 1] [N, 3]: texture, vertex or main colour."""
    visual = mesh.visual
    if visual.kind == "texture" and getattr(visual.material, "image", None) is not None:
        points, faces, colors = trimesh.sample.sample_surface(mesh, count, sample_color=True, seed=seed)
        return points, faces, colors[:, :3] / 255.0
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)[:2]
    if visual.kind == "vertex":
        bary = trimesh.triangles.points_to_barycentric(mesh.triangles[faces], points)
        corners = visual.vertex_colors[mesh.faces[faces]][..., :3] / 255.0  # [N, 3, 3]
        return points, faces, np.einsum("nk,nkc->nc", bary, corners)
    return points, faces, np.tile(np.asarray(visual.main_color[:3]) / 255.0, (count, 1))


def quats_facing(normals: np.ndarray) -> np.ndarray:  # [N, 3] -> [N, 4] wxyz
    """Rotations taking the local z axis onto each normal (the shortest arc)."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    w = 1.0 + n[:, 2]
    q = np.stack([w, -n[:, 1], n[:, 0], np.zeros(len(n))], 1)  # z x n = (-n_y, n_x, 0)
    flipped = w < 1e-6  # normal along -z: turn half a circle about x
    q[flipped] = [0.0, 1.0, 0.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def observed_colors(points: np.ndarray, images: np.ndarray, depths: np.ndarray, viewmats: np.ndarray,
                    Ks: np.ndarray, tolerance: float = 2e-3) -> tuple[np.ndarray, np.ndarray]:
    """Mean colour [N, 3] of each point over the views that see it (depth test), and how many do [N].

    points: np.ndarray,  # [N, 3] world
    images: np.ndarray,  # [V, H, W, 3] in [0, 1]
    depths: np.ndarray,  # [V, H, W] metres along the view axis, 0 where nothing was hit
    viewmats: np.ndarray,  # [V, 4, 4] world-to-camera
    """
    height, width = depths.shape[1:]
    total, seen = np.zeros((len(points), 3)), np.zeros(len(points))
    for image, depth, view, K in zip(images, depths, viewmats, Ks, strict=True):
        cam = points @ view[:3, :3].T + view[:3, 3]
        z = np.maximum(cam[:, 2], 1e-9)
        u, v = K[0, 0] * cam[:, 0] / z + K[0, 2], K[1, 1] * cam[:, 1] / z + K[1, 2]
        ok = (cam[:, 2] > 0) & (u >= 0) & (u < width) & (v >= 0) & (v < height)
        u, v = np.where(ok, u, 0).astype(np.int64), np.where(ok, v, 0).astype(np.int64)
        ok &= np.abs(depth[v, u] - cam[:, 2]) < tolerance
        total[ok] += image[v[ok], u[ok]]
        seen += ok
    return total / np.maximum(seen, 1)[:, None], seen
