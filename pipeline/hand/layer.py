"""A batched, differentiable MANO layer in torch, written from the SMPL/MANO skinning equations."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from pipeline.core.rotations import axis_angle_to_matrix
from pipeline.hand.asset import HandAsset

# 21-joint orders: MANO's is the 16 skeleton joints then the tips (thumb, index, middle, ring, pinky).
OPENPOSE_ORDER = (0, 13, 14, 15, 16, 1, 2, 3, 17, 4, 5, 6, 18, 10, 11, 12, 19, 7, 8, 9, 20)
_LEVELS = ((1, 4, 7, 10, 13), (2, 5, 8, 11, 14), (3, 6, 9, 12, 15))


@dataclass
class HandOutput:
    """Posed hand: vertices [B, 778, 3], skeleton joints [B, 16, 3], 21 joints with tips [B, 21, 3]."""

    vertices: Tensor
    joints: Tensor
    joints21: Tensor
    transforms: Tensor  # [B, 16, 4, 4] world transforms of the joints' frames


class HandLayer(torch.nn.Module):
    """MANO forward kinematics and linear blend skinning for any HandAsset."""

    def __init__(self, asset: HandAsset, flat_hand_mean: bool = False, use_pca: bool = False,
                 num_pca_comps: int = 45, joint_order: str = "mano", dtype: torch.dtype = torch.float32) -> None:
        super().__init__()
        if joint_order not in ("mano", "openpose"):
            raise ValueError(f"joint_order must be 'mano' or 'openpose', not {joint_order!r}")
        if not 1 <= num_pca_comps <= 45:
            raise ValueError(f"num_pca_comps must be in 1..45, not {num_pca_comps}")
        self.asset_name, self.asset_checksum = asset.name, asset.checksum()
        self.flat_hand_mean, self.use_pca, self.joint_order = flat_hand_mean, use_pca, joint_order

        def buf(name: str, value, kind=dtype) -> None:
            self.register_buffer(name, torch.as_tensor(value, dtype=kind), persistent=False)

        buf("v_template", asset.v_template)
        buf("shapedirs", asset.shapedirs)
        buf("posedirs", asset.posedirs.reshape(-1, 135).T)
        buf("J_regressor", asset.J_regressor)
        buf("weights", asset.weights)
        buf("hands_mean", asset.hands_mean)
        buf("components", asset.hands_components[:num_pca_comps])
        buf("faces", asset.faces, torch.long)
        buf("sealed_faces", asset.sealed_faces, torch.long)
        buf("tips", asset.tip_vertices, torch.long)
        self.parents = [int(p) for p in asset.parents]

    def full_pose(self, hand_pose: Tensor) -> Tensor:  # [B, 45 | 15, 3 | ncomps | 15, 3, 3] -> [B, 15, 3, 3]
        """Per-joint rotation matrices from axis-angle, PCA coefficients or rotation matrices."""
        if hand_pose.dim() == 4:
            return hand_pose
        if self.use_pca:
            hand_pose = hand_pose @ self.components
        hand_pose = hand_pose.reshape(hand_pose.shape[0], 45)
        if not self.flat_hand_mean:
            hand_pose = hand_pose + self.hands_mean
        return axis_angle_to_matrix(hand_pose.reshape(-1, 15, 3))

    def forward(self, global_orient: Tensor, hand_pose: Tensor, betas: Tensor | None = None,
                transl: Tensor | None = None) -> HandOutput:
        """Pose the hand; global_orient [B, 3] or [B, 3, 3], betas [B, 10], transl [B, 3] (metres)."""
        batch = global_orient.shape[0]
        root = global_orient if global_orient.dim() == 3 else axis_angle_to_matrix(global_orient)
        rot = torch.cat([root[:, None], self.full_pose(hand_pose)], dim=1)  # [B, 16, 3, 3]
        betas = betas if betas is not None else rot.new_zeros(batch, 10)
        v_shaped = self.v_template + torch.einsum("bl,vkl->bvk", betas, self.shapedirs)
        rest_joints = torch.einsum("jv,bvk->bjk", self.J_regressor, v_shaped)
        eye = torch.eye(3, dtype=rot.dtype, device=rot.device)
        pose_feature = (rot[:, 1:] - eye).reshape(batch, 135)
        v_posed = v_shaped + (pose_feature @ self.posedirs).reshape(batch, -1, 3)
        world = self._chain(rot, rest_joints)
        joints = world[:, :, :3, 3]
        skin = world.clone()
        skin[:, :, :3, 3] = joints - torch.einsum("bjkl,bjl->bjk", world[:, :, :3, :3], rest_joints)
        per_vertex = torch.einsum("vj,bjmn->bvmn", self.weights, skin)
        verts = torch.einsum("bvkl,bvl->bvk", per_vertex[..., :3, :3], v_posed) + per_vertex[..., :3, 3]
        if transl is not None:
            verts, joints = verts + transl[:, None], joints + transl[:, None]
            world = _translate(world, transl)
        joints21 = torch.cat([joints, verts[:, self.tips]], dim=1)
        if self.joint_order == "openpose":
            joints21 = joints21[:, list(OPENPOSE_ORDER)]
        return HandOutput(vertices=verts, joints=joints, joints21=joints21, transforms=world)

    def _chain(self, rot: Tensor, rest_joints: Tensor) -> Tensor:  # -> [B, 16, 4, 4]
        """World transforms of every joint, composed level by level down the kinematic tree."""
        batch = rot.shape[0]
        offsets = rest_joints.clone()
        offsets[:, 1:] = rest_joints[:, 1:] - rest_joints[:, self.parents[1:]]
        local = torch.zeros(batch, 16, 4, 4, dtype=rot.dtype, device=rot.device)
        local[:, :, :3, :3] = rot
        local[:, :, :3, 3] = offsets
        local[:, :, 3, 3] = 1.0
        world = [local[:, 0]] + [None] * 15
        for level in _LEVELS:
            parents = torch.stack([world[self.parents[j]] for j in level], dim=1)
            for j, w in zip(level, (parents @ local[:, list(level)]).unbind(1), strict=True):
                world[j] = w
        return torch.stack(world, dim=1)


def _translate(world: Tensor, transl: Tensor) -> Tensor:  # [B, 16, 4, 4], [B, 3] -> [B, 16, 4, 4]
    out = world.clone()
    out[:, :, :3, 3] = out[:, :, :3, 3] + transl[:, None]
    return out
