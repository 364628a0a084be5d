"""The hand's 3DGS model: Gaussians bound to the hand asset's faces, initialised on the rest mesh, and
its PLY form (rest-pose Gaussians for viewers, local parameters and face index as extra properties)."""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from pipeline.hand import HandAsset, HandLayer
from pipeline.handsplat.binding import face_frames, local_coordinates, pose_gaussians
from pipeline.splat.gaussians import Gaussians
from pipeline.splat.ply import PlyError, Splats

LOCAL = ("local_x", "local_y", "local_z", "local_rot_0", "local_rot_1", "local_rot_2", "local_rot_3",
         "local_scale_0", "local_scale_1", "local_scale_2")


def rest_vertices(asset: HandAsset) -> Tensor:  # -> [1, 778, 3]
    """The asset's mesh in the flat (zero) pose, as the hand views' poses are absolute."""
    layer = HandLayer(asset, flat_hand_mean=True)
    with torch.no_grad():
        return layer(torch.zeros(1, 3), torch.zeros(1, 45)).vertices


def faces_of(asset: HandAsset) -> Tensor:  # -> [F + C, 3] long
    """The faces Gaussians bind to: the asset's, with the wrist cap."""
    return torch.as_tensor(asset.sealed_faces, dtype=torch.long)


def bind_to_faces(asset: HandAsset, per_face: int, sh_degree: int, seed: int = 0) -> Gaussians:
    """per_face flat Gaussians on every face of the rest mesh (uniform barycentric samples), mid-grey."""
    gen = torch.Generator().manual_seed(seed)
    faces = faces_of(asset)
    verts = rest_vertices(asset)
    frames = face_frames(verts, faces)
    face_index = torch.arange(len(faces)).repeat_interleave(per_face)
    bary = torch.rand(len(face_index), 3, generator=gen)
    bary = bary / bary.sum(-1, keepdim=True)
    points = torch.einsum("gk,gkd->gd", bary, verts[0, faces[face_index]])
    v = verts[0, faces]
    area = 0.5 * torch.linalg.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]).norm(dim=-1)
    side = (torch.sqrt(area / per_face) / frames.scales[0])[face_index]  # local units
    log_scales = torch.log(torch.stack([side, 0.2 * side, side], -1))  # thin along the normal (local y)
    n, k = len(face_index), (sh_degree + 1) ** 2
    return Gaussians(face_index=face_index, means=local_coordinates(frames, face_index, points),
                     quats=torch.tensor([[1.0, 0, 0, 0]]).repeat(n, 1), log_scales=log_scales,
                     opacity_logits=torch.full((n,), 2.0), sh0=torch.zeros(n, 1, 3), shN=torch.zeros(n, k - 1, 3))


def to_splats(model: Gaussians, asset: HandAsset) -> Splats:
    """The PLY form: rest-pose Gaussians, plus face index and local parameters, and the asset's checksum."""
    with torch.no_grad():
        means, quats, log_scales = pose_gaussians(face_frames(rest_vertices(asset), faces_of(asset)),
                                                  model.face_index, model.means, model.quats, model.log_scales)
    local = torch.cat([model.means, model.quats, model.log_scales], 1).detach().numpy().astype(np.float32)
    splats = model.to_splats()
    splats.means, splats.quats = means[0].numpy().astype(np.float32), quats[0].numpy().astype(np.float32)
    splats.log_scales = log_scales[0].numpy().astype(np.float32)
    splats.extras = {"face_index": model.face_index.numpy().astype(np.int32),
                     **{name: local[:, i] for i, name in enumerate(LOCAL)}}
    splats.comments = {"hand_asset": asset.name, "hand_asset_sha256": asset.checksum()}
    return splats


REST_TOLERANCE_M = 1e-5  # a stored rest-pose mean this far from where its local parameters put it: another asset


def from_splats(splats: Splats, asset: HandAsset, source: str = "PLY") -> Gaussians:
    """The bound model of a hand PLY; PlyError when it lacks the binding or was bound to another asset (by the
    header's checksum, or, where a tool dropped the header comments, by its rest-pose means)."""
    missing = [n for n in ("face_index", *LOCAL) if n not in splats.extras]
    if missing:
        raise PlyError(f"{source}: not a bound hand model, missing properties {missing}")
    bound_to = splats.comments.get("hand_asset_sha256")
    if bound_to is not None and bound_to != asset.checksum():
        raise PlyError(f"{source}: bound to hand asset {bound_to}, not to {asset.name} ({asset.checksum()})")
    face_index = torch.as_tensor(splats.extras["face_index"].astype(np.int64))
    faces = len(asset.sealed_faces)
    if face_index.min() < 0 or face_index.max() >= faces:
        raise PlyError(f"{source}: face index outside the asset's {faces} faces (wrist cap included)")
    local = torch.as_tensor(np.stack([splats.extras[n] for n in LOCAL], 1).astype(np.float32))
    sh = torch.as_tensor(splats.sh)
    model = Gaussians(face_index=face_index, means=local[:, :3], quats=local[:, 3:7], log_scales=local[:, 7:],
                      opacity_logits=torch.as_tensor(splats.opacity_logits), sh0=sh[:, :1], shN=sh[:, 1:])
    off = rest_offset(model, asset, torch.as_tensor(splats.means))
    if off > REST_TOLERANCE_M:
        raise PlyError(f"{source}: its Gaussians lie up to {off * 1000:.3g} mm from where their face binding puts "
                       f"them on {asset.name} ({asset.checksum()}): bound to another hand asset")
    return model


def rest_offset(model: Gaussians, asset: HandAsset, means: Tensor) -> float:  # means: [N, 3] stored rest-pose
    """The largest distance (m) between stored rest-pose means and those model's binding gives on asset's mesh."""
    with torch.no_grad():
        posed, _, _ = pose_gaussians(face_frames(rest_vertices(asset), faces_of(asset)), model.face_index,
                                     model.means, model.quats, model.log_scales)
    return float((posed[0] - means).norm(dim=-1).max()) if len(means) else 0.0
