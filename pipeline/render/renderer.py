"""One reusable off-screen scene: an object, optionally a hand, a camera with a headlight.

Appearance, the same for every kind of view: white background, ambient light 0.35 plus a
directional light at the camera, textures shown unmodulated (white diffuse), untextured objects in
their base colour, the hand in a deterministic skin colouring (pipeline.render.skin).

Anti-aliasing: OSMesa renders without it, so a renderer with supersample s > 1 draws s x s samples per
pixel and averages their colours (a box filter over the pixel's area); a pixel's label is the one most
of its samples carry (ties to the higher label: hand over object over background) and its depth the
nearest depth among its samples carrying that label.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import trimesh

from pipeline.render.cameras import intrinsics
from pipeline.render.gl import load_pyrender

BACKGROUND = 0
OBJECT = 1
HAND = 2
_OPENCV_TO_OPENGL = np.diag([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True)
class Frame:
    """One render: colour, linear depth along the view axis and per-pixel labels."""

    rgb: np.ndarray  # [H, W, 3] uint8
    depth: np.ndarray  # [H, W] float32 metres, 0 where nothing was hit
    labels: np.ndarray  # [H, W] uint8: BACKGROUND, OBJECT or HAND


def object_mesh(mesh: trimesh.Trimesh, base_color: np.ndarray) -> trimesh.Trimesh:
    """A copy ready to render: textures unmodulated, or vertex colours of base_color when untextured."""
    out = mesh.copy()
    if out.visual.kind == "texture" and getattr(out.visual.material, "image", None) is not None:
        out.visual.material.diffuse = np.array([255, 255, 255, 255], dtype=np.uint8)
    elif out.visual.kind != "vertex":
        rgba = np.append(np.clip(np.asarray(base_color) * 255, 0, 255), 255).astype(np.uint8)
        out.visual = trimesh.visual.ColorVisuals(out, vertex_colors=np.tile(rgba, (len(out.vertices), 1)))
    return out


@functools.cache
def _labelled_node(pr) -> type:
    """pyrender's Node hashed by a fixed label. pyrender keeps mesh nodes in a set and draws them in its order
    (sorted only by distance, a tie here); with nodes hashed by address that order, and so who wins an exact depth
    tie between hand and object, changed from run to run."""

    class LabelledNode(pr.Node):
        def __init__(self, label: int, **kwargs) -> None:
            super().__init__(**kwargs)
            self.label = label

        def __hash__(self) -> int:
            return self.label

    return LabelledNode


class Renderer:
    """A pyrender scene and off-screen context reused across views; only meshes and cameras change."""

    def __init__(self, width: int, height: int, fov_deg: float, supersample: int = 1) -> None:
        self.pyrender = load_pyrender()
        pr = self.pyrender
        self.width, self.height, self.fov_deg, self.supersample = width, height, fov_deg, supersample
        self.scene = pr.Scene(bg_color=[1.0, 1.0, 1.0, 1.0], ambient_light=[0.35, 0.35, 0.35])
        fx, fy, cx, cy = (supersample * v for v in intrinsics(width, height, fov_deg))
        self.camera = self.scene.add(pr.IntrinsicsCamera(fx, fy, cx, cy, znear=0.01, zfar=20.0))
        self.light = self.scene.add(pr.DirectionalLight(color=[1.0, 1.0, 1.0], intensity=2.5))
        self.renderer = pr.OffscreenRenderer(width * supersample, height * supersample)
        self.nodes: dict[int, object] = {}

    def set_mesh(self, label: int, mesh: trimesh.Trimesh | None, smooth: bool = True) -> None:
        """Place (or remove, with None) the object or the hand mesh, in world coordinates."""
        if label in self.nodes:
            self.scene.remove_node(self.nodes.pop(label))
        if mesh is not None:
            node = _labelled_node(self.pyrender)(label, mesh=self.pyrender.Mesh.from_trimesh(mesh, smooth=smooth))
            self.scene.add_node(node)
            self.nodes[label] = node

    def render(self, c2w: np.ndarray) -> Frame:
        """Render from an OpenCV camera-to-world pose [4, 4]."""
        pose = c2w @ _OPENCV_TO_OPENGL
        self.scene.set_pose(self.camera, pose)
        self.scene.set_pose(self.light, pose)
        rgb, depth = self.renderer.render(self.scene)
        return downsample(rgb[..., :3], depth.astype(np.float32), self._labels(depth), self.supersample)

    def _labels(self, depth: np.ndarray) -> np.ndarray:
        """Each sample's label [H s, W s] uint8: with one mesh in the scene, where the colour pass hit it (the same
        pixels a segmentation pass covers); with both, from a segmentation pass."""
        if len(self.nodes) == 1:
            (label,) = self.nodes
            return np.where(depth > 0, np.uint8(label), np.uint8(BACKGROUND))
        colors = {node: np.array([label, 0, 0], dtype=np.uint8) for label, node in self.nodes.items()}
        seg, _ = self.renderer.render(self.scene, flags=self.pyrender.RenderFlags.SEG, seg_node_map=colors)
        return seg[..., 0].astype(np.uint8)

    def close(self) -> None:
        self.renderer.delete()


def downsample(rgb: np.ndarray, depth: np.ndarray, labels: np.ndarray, s: int) -> Frame:
    """A Frame from s x s samples per pixel: mean colour (rounded half to even), majority label (ties to the later
    of background, object, hand), nearest depth of that label. The samples are taken as s x s strided slices, in
    integers where they can be: the same values as averaging each pixel's block in float32, at a fraction of the cost.

    rgb: np.ndarray,  # [H s, W s, 3] uint8
    depth: np.ndarray,  # [H s, W s] float32, 0 where nothing was hit
    labels: np.ndarray,  # [H s, W s] uint8
    """
    if s == 1:
        return Frame(rgb=np.ascontiguousarray(rgb), depth=depth, labels=np.ascontiguousarray(labels))
    h, w, n = labels.shape[0] // s, labels.shape[1] // s, s * s
    offsets = [(i, j) for i in range(s) for j in range(s)]
    sample = lambda a, i, j: a[i:h * s:s, j:w * s:s]  # noqa: E731  the (i, j)-th sample of every pixel
    q, r = np.divmod(sum(sample(rgb, i, j).astype(np.uint32) for i, j in offsets), n)
    mean_rgb = (q + (2 * r > n) + ((2 * r == n) & (q % 2 == 1))).astype(np.uint8)
    samples = [sample(labels, i, j) for i, j in offsets]
    votes = np.stack([sum((v == k).astype(np.int32) for v in samples) * 4 + rank
                      for rank, k in enumerate((BACKGROUND, OBJECT, HAND))], -1)
    label = votes.argmax(-1).astype(np.uint8)
    near = np.full((h, w), np.inf, np.float32)
    for (i, j), v in zip(offsets, samples, strict=True):
        near = np.where(v == label, np.minimum(near, sample(depth, i, j)), near)
    return Frame(rgb=mean_rgb, depth=np.where(np.isfinite(near) & (label > 0), near, 0).astype(np.float32),
                 labels=label)
