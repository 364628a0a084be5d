"""Images the report renders: grasps from 3DGS (the bound hand posed by a grasp with the object's model) and
MuJoCo snapshots of trials after the hand has closed."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import torch

from pipeline.core.views import load_views
from pipeline.hand import HandAsset, HandLayer
from pipeline.handsplat.model import faces_of
from pipeline.handsplat.scene import render_scene
from pipeline.sim.runner import GraspToTest, TrialRunner
from pipeline.sim.trial import close_hand
from pipeline.splat.gaussians import Gaussians


@torch.no_grad()
def grasp_renders(asset: HandAsset, hand: Gaussians, obj: Gaussians, view: dict, grasps: list[tuple[GraspToTest, str]],
                  base: Path, backend: str = "auto", turntable: int = 0) -> list[tuple[np.ndarray, str]]:
    """(image [H, W, 3] in [0, 1], caption) of each grasp (object frame) seen from one grasp view's camera; with
    turntable frames, then (frames [F, H, W, 3], caption) of each seen from that camera turned about the object's
    vertical axis in turntable equal steps."""
    layer, faces = HandLayer(asset), faces_of(asset)
    target, _ = load_views([view], base)
    t = lambda a: torch.as_tensor(np.asarray(a, np.float32))[None]  # noqa: E731
    orbit = target.viewmats[0] @ turn_about_z(turntable) if turntable else target.viewmats[:0]  # [F, 4, 4]
    viewmats = torch.cat([target.viewmats, orbit])  # [1 + F, 4, 4] world-to-camera, the view's own first
    Ks = target.Ks[:1].expand(len(viewmats), 3, 3)
    out, turns = [], []
    for g, caption in grasps:  # one render per grasp: the view, then the turntable's frames
        scene = render_scene(hand, layer, faces, t(g.hand_rot), t(g.hand_pose), t(g.betas), t(g.hand_trans), [obj],
                             None, viewmats[None], Ks[None], *target.size, torch.ones(3), backend)
        rgb = scene.rgb[0].clamp(0, 1).numpy()
        out.append((rgb[0], caption))
        turns += [(rgb[1:], f"{caption}, turntable")] if turntable else []
    return out + turns


def turn_about_z(frames: int) -> torch.Tensor:  # -> [F, 4, 4]
    """Rotations about the object frame's z axis (its vertical) by k / frames of a turn, k = 0 .. frames - 1."""
    angle = torch.arange(frames, dtype=torch.float32) * (2 * np.pi / frames)
    out = torch.eye(4).repeat(frames, 1, 1)
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = angle.cos(), -angle.sin(), angle.sin(), angle.cos()
    return out


BACKGROUND = (236, 236, 236)  # the snapshots' backdrop: light, so the dark hand and object stand out


def snapshot(model: mujoco.MjModel, data: mujoco.MjData, height: int = 240, width: int = 320) -> np.ndarray:
    """RGB uint8 [height, width, 3] of the scene from a camera looking at the object, lit by a bright headlight,
    on a light background (the pixels no geom covers)."""
    model.vis.headlight.ambient[:] = 0.45
    model.vis.headlight.diffuse[:] = 0.65
    model.vis.headlight.specular[:] = 0.2
    renderer = mujoco.Renderer(model, height, width)
    try:
        camera = mujoco.MjvCamera()
        camera.lookat[:] = data.body("object").xpos
        camera.distance, camera.azimuth, camera.elevation = 0.45, 135.0, -25.0
        renderer.update_scene(data, camera=camera)
        rgb = renderer.render().copy()
        renderer.enable_segmentation_rendering()
        renderer.update_scene(data, camera=camera)
        rgb[renderer.render()[..., 0] < 0] = BACKGROUND
        return rgb
    finally:
        renderer.close()


def trial_snapshots(runner: TrialRunner, cases: list[tuple[GraspToTest, list, str, str]]
                    ) -> list[tuple[np.ndarray, str]]:
    """(image, caption) of each (grasp, collision parts, hand, caption) once the trial has closed the hand."""
    out = []
    for g, parts, hand, caption in cases:
        placed = runner.place(g, parts, hand)
        data = mujoco.MjData(placed.model)
        close_hand(placed.model, data, placed.control, runner.protocol)
        out.append((snapshot(placed.model, data), caption))
    return out
