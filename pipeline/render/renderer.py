"""One reusable off-screen scene: an object, optionally a hand, a camera with a headlight.

Appearance, the same for every kind of view: white background, ambient light 0.35 plus a
directional light at the camera, textures shown unmodulated (white diffuse), untextured objects in
their base colour, the hand in a deterministic skin colouring (pipeline.render.skin).
"""

from __future__ import annotations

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


class Renderer:
    """A pyrender scene and off-screen context reused across views; only meshes and cameras change."""

    def __init__(self, width: int, height: int, fov_deg: float) -> None:
        self.pyrender = load_pyrender()
        pr = self.pyrender
        self.width, self.height, self.fov_deg = width, height, fov_deg
        self.scene = pr.Scene(bg_color=[1.0, 1.0, 1.0, 1.0], ambient_light=[0.35, 0.35, 0.35])
        fx, fy, cx, cy = intrinsics(width, height, fov_deg)
        self.camera = self.scene.add(pr.IntrinsicsCamera(fx, fy, cx, cy, znear=0.01, zfar=20.0))
        self.light = self.scene.add(pr.DirectionalLight(color=[1.0, 1.0, 1.0], intensity=2.5))
        self.renderer = pr.OffscreenRenderer(width, height)
        self.nodes: dict[int, object] = {}

    def set_mesh(self, label: int, mesh: trimesh.Trimesh | None, smooth: bool = True) -> None:
        """Place (or remove, with None) the object or the hand mesh, in world coordinates."""
        if label in self.nodes:
            self.scene.remove_node(self.nodes.pop(label))
        if mesh is not None:
            self.nodes[label] = self.scene.add(self.pyrender.Mesh.from_trimesh(mesh, smooth=smooth))

    def render(self, c2w: np.ndarray) -> Frame:
        """Render from an OpenCV camera-to-world pose [4, 4]."""
        pose = c2w @ _OPENCV_TO_OPENGL
        self.scene.set_pose(self.camera, pose)
        self.scene.set_pose(self.light, pose)
        rgb, depth = self.renderer.render(self.scene)
        colors = {node: np.array([label, 0, 0], dtype=np.uint8) for label, node in self.nodes.items()}
        seg, _ = self.renderer.render(self.scene, flags=self.pyrender.RenderFlags.SEG, seg_node_map=colors)
        return Frame(rgb=np.ascontiguousarray(rgb[..., :3]), depth=depth.astype(np.float32),
                     labels=np.ascontiguousarray(seg[..., 0]).astype(np.uint8))

    def close(self) -> None:
        self.renderer.delete()
