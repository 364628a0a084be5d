"""A small dependency-free point-splat renderer for contact sheets people can look at."""

from __future__ import annotations

import numpy as np
import trimesh
from PIL import Image, ImageDraw

from pipeline.core import atomic

BACKGROUND = 245


def surface_points(vertices: np.ndarray, faces: np.ndarray, count: int, seed: int, color: np.ndarray,
                   uv: np.ndarray | None = None, texture: np.ndarray | None = None):
    """Points [N, 3], normals [N, 3] and colours [N, 3] sampled on a mesh, coloured by its texture."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    points, face_ids = trimesh.sample.sample_surface(mesh, count, seed=seed)
    normals = mesh.face_normals[face_ids]
    colors = np.tile(color, (len(points), 1))
    if uv is not None and texture is not None:
        bary = trimesh.triangles.points_to_barycentric(mesh.triangles[face_ids], points)
        st = np.einsum("nk,nkj->nj", bary, uv[faces[face_ids]])
        h, w = texture.shape[:2]
        px = np.clip((st[:, 0] % 1.0) * (w - 1), 0, w - 1).astype(int)
        py = np.clip((1 - st[:, 1] % 1.0) * (h - 1), 0, h - 1).astype(int)
        colors = texture[py, px, :3] / 255.0
    return points, normals, colors


def render_points(points: np.ndarray, normals: np.ndarray, colors: np.ndarray, c2w: np.ndarray, size: int,
                  fov_deg: float) -> np.ndarray:
    """RGB uint8 image [size, size, 3] of shaded points seen by an OpenCV camera-to-world c2w."""
    w2c = np.linalg.inv(c2w)
    cam = points @ w2c[:3, :3].T + w2c[:3, 3]
    front = cam[:, 2] > 1e-3
    cam, n, col = cam[front], normals[front] @ w2c[:3, :3].T, colors[front]
    f = 0.5 * size / np.tan(np.deg2rad(fov_deg) / 2)
    x = np.floor(f * cam[:, 0] / cam[:, 2] + size / 2).astype(int)
    y = np.floor(f * cam[:, 1] / cam[:, 2] + size / 2).astype(int)
    shade = 0.35 + 0.65 * np.abs((n * cam).sum(1) / np.linalg.norm(cam, axis=1))
    img = np.full((size, size, 3), BACKGROUND / 255.0)
    order = np.argsort(-cam[:, 2])  # far to near, so nearer points overwrite
    for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
        xs, ys = x[order] + dx, y[order] + dy
        ok = (xs >= 0) & (xs < size) & (ys >= 0) & (ys < size)
        img[ys[ok], xs[ok]] = (col[order] * shade[order, None])[ok]
    return np.clip(img * 255, 0, 255).astype(np.uint8)


def contact_sheet(tiles: list[list[np.ndarray]], captions: list[str]) -> Image.Image:
    """Grid image: one column per entry of tiles (each a list of equally sized views), captions below."""
    size = tiles[0][0].shape[0]
    rows = max(len(col) for col in tiles)
    sheet = Image.new("RGB", (size * len(tiles), size * rows + 14), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    for c, (column, caption) in enumerate(zip(tiles, captions, strict=True)):
        for r, tile in enumerate(column):
            sheet.paste(Image.fromarray(tile), (c * size, r * size))
        draw.text((c * size + 3, rows * size + 2), caption, fill=(40, 40, 40))
    return sheet


def write_contact_sheet(path, tiles: list[list[np.ndarray]], captions: list[str]) -> None:
    """contact_sheet(tiles, captions) written as a PNG, atomically."""
    atomic.write_png(path, np.asarray(contact_sheet(tiles, captions)))


def write_side_by_side(path, pairs: list, psnr: float) -> None:
    """Ground truth (top) over a render (bottom) for a few (ground truth, render) pairs in [0, 1], captioned
    with the PSNR."""
    tiles = [[(gt * 255).round().astype(np.uint8), (fit_ * 255).round().astype(np.uint8)] for gt, fit_ in pairs]
    captions = [f"{psnr:.1f} dB" if i == 0 else "" for i in range(len(tiles))]
    write_contact_sheet(path, tiles, captions)
