"""Views of the hand alone in varied poses, for fitting the hand's 3DGS model."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import torch
import trimesh

from pipeline.core import camera, tables
from pipeline.hand import HandLayer, anatomy
from pipeline.hand.asset import HandAsset
from pipeline.render.cameras import orbit
from pipeline.render.records import encode_view, view_row
from pipeline.render.renderer import HAND, Renderer
from pipeline.render.skin import skin_colors

POSE_SEED = 11


def hand_pose_set(asset: HandAsset, grasp_poses: np.ndarray, count: int, heldout_every: int) -> pa.Table:
    """Open hand, then grasp poses (absolute [G, 45]), then synergy samples, count in all."""
    frames = anatomy.joint_frames(asset.rest_joints())
    poses = [np.zeros(45)] + list(grasp_poses[: max(0, count // 2 - 1)])
    sources = ["open"] + ["grasp"] * (len(poses) - 1)
    extra = count - len(poses)
    if extra > 0:
        poses += list(anatomy.sample_synergy_poses(frames, extra, POSE_SEED))
        sources += ["random"] * extra
    ids = list(range(len(poses)))
    splits = ["test" if (i % heldout_every) == heldout_every - 1 else "train" for i in ids]
    return tables.build_table(tables.HAND_POSES, {"pose_id": ids, "source": sources, "split": splits,
                                                  "hand_pose": np.array(poses, np.float32)})


def render_hand_views(renderer: Renderer, asset: HandAsset, poses: pa.Table, views: int, settings) -> list[dict]:
    """views renders of every pose in poses (the scene must hold no object), PNGs named hand/<view>."""
    layer = HandLayer(asset, flat_hand_mean=True)
    colors = skin_colors(asset)
    rows = []
    for pose in poses.to_pylist():
        with torch.no_grad():
            verts = layer(torch.zeros(1, 3), torch.as_tensor(pose["hand_pose"])[None]).vertices[0].numpy()
        renderer.set_mesh(HAND, trimesh.Trimesh(verts, asset.sealed_faces, vertex_colors=colors, process=False))
        center = 0.5 * (verts.max(axis=0) + verts.min(axis=0))
        radius = camera.distance_for_fov(float(np.linalg.norm(verts - center, axis=1).max()), settings.fov_deg,
                                         fill=0.9)
        for k, c2w in enumerate(orbit(center, radius, views, upper_only=False)):
            view_id = f"hand-{pose['pose_id']:03d}-{k:02d}"
            rows.append(view_row(view_id, "hand", None, None, pose["split"], c2w,
                                 encode_view(renderer.render(c2w), view_id, "hand"), settings,
                                 pose_id=pose["pose_id"]))
    renderer.set_mesh(HAND, None)
    return rows
