"""Energy-based grasp optimisation in torch (DexGraspNet-style terms, one batch of candidates)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from scipy.spatial.transform import Rotation
from torch import Tensor

from pipeline.core.rotations import axis_angle_to_matrix
from pipeline.grasp import energy
from pipeline.grasp.handparts import DIGIT_CHAINS, HandParts, hand_parts
from pipeline.grasp.init import Placement, pinch_frame
from pipeline.grasp.surface import ObjectSurface
from pipeline.hand import HandLayer, anatomy
from pipeline.hand.asset import HandAsset

# Open pre-shape (anatomical degrees: flexion, abduction, twist): fingers slightly curved, thumb out.
OPEN_FINGER = ((10, 0, 0), (10, 0, 0), (5, 0, 0))
OPEN_THUMB = ((0, 10, 0), (0, 0, 0), (0, 0, 0))


@dataclass(frozen=True)
class GraspSettings:
    """Optimiser and energy weights; the defaults are what the embedded default is built with."""

    steps: int = 200
    lr_rot: float = 0.01
    lr_trans: float = 0.001
    lr_pose: float = 0.05
    digit_weights: tuple = (2.0, 1.0, 1.0, 0.6, 0.4)  # thumb, index, middle, ring, pinky
    penetration_ramp: float = 100.0  # the penetration weight grows this much over the run (contacts form first)
    guide_until: float = 1.0  # fraction of the run during which the digits are led to their landing points
    weights: dict = field(default_factory=lambda: {"contact": 1.0, "penetration": 3.0, "wrench": 0.5,
                                                   "table": 3.0, "self": 2.0, "prior": 0.05, "guide": 1.0})


def open_angles() -> np.ndarray:
    """Anatomical angles [15, 3] (radians) of the open pre-shape, in MANO joint order."""
    angles = np.zeros((15, 3))
    for chain_id, chain in enumerate(anatomy.CHAINS):
        for pos, j in enumerate(chain):
            angles[j - 1] = (OPEN_THUMB if chain_id == anatomy.THUMB else OPEN_FINGER)[pos]
    return np.deg2rad(angles)


class GraspModel:
    """A hand model prepared for optimisation: layer, joint frames, limits and parts."""

    def __init__(self, asset: HandAsset) -> None:
        self.asset = asset
        self.layer = HandLayer(asset, flat_hand_mean=True)
        self.parts: HandParts = hand_parts(asset)
        self.rest_wrist = asset.rest_joints()[0]
        self.frames = torch.as_tensor(anatomy.joint_frames(asset.rest_joints()), dtype=torch.float32)
        limits = torch.as_tensor(np.deg2rad(anatomy.JOINT_LIMITS_DEG), dtype=torch.float32)
        self.lo, self.hi = limits[..., 0], limits[..., 1]
        relaxed = anatomy.axis_angle_to_anatomical(asset.hands_mean, anatomy.joint_frames(asset.rest_joints()))
        self.relaxed = torch.as_tensor(relaxed, dtype=torch.float32).clamp(self.lo, self.hi)
        out = self.layer(torch.zeros(1, 3), self.pose(torch.as_tensor(open_angles()[None], dtype=torch.float32)))
        self.pinch = pinch_frame(out.vertices[0].detach().numpy().astype(np.float64), self.parts.pads,
                                 self.parts.palm_normal, self.parts.palm_point)
        longest = max(len(d) for d in self.parts.digit_vertices)
        self.digit_index = torch.as_tensor(np.stack([np.resize(d, longest) for d in self.parts.digit_vertices]))
        keypoints = [j for chain in DIGIT_CHAINS for j in chain[1:]] + list(range(16, 21))
        digit_of = [d for d, chain in enumerate(DIGIT_CHAINS) for _ in chain[1:]] + [0, 1, 2, 3, 4]
        self.keypoints, self.digit_of = keypoints, torch.as_tensor(digit_of)

    def angles(self, z: Tensor) -> Tensor:  # [B, 15, 3] -> [B, 15, 3]
        """Anatomical angles inside the joint limits from unconstrained parameters."""
        return self.lo + (self.hi - self.lo) * torch.sigmoid(z)

    def unconstrained(self, angles: np.ndarray) -> Tensor:  # [B, 15, 3] -> [B, 15, 3]
        a = torch.as_tensor(angles, dtype=torch.float32)
        frac = ((a - self.lo) / (self.hi - self.lo)).clamp(0.02, 0.98)
        return torch.log(frac / (1 - frac))

    def pose(self, angles: Tensor) -> Tensor:  # [B, 15, 3] -> [B, 45]
        """Absolute axis-angle pose from anatomical angles."""
        return torch.einsum("bjk,jkl->bjl", angles, self.frames).reshape(angles.shape[0], 45)

    def open_pose(self) -> np.ndarray:  # -> [45]
        """Absolute axis-angle pose of the open pre-shape."""
        return self.pose(torch.as_tensor(open_angles()[None], dtype=torch.float32))[0].numpy().astype(np.float64)


@dataclass(frozen=True)
class OptimResult:
    rot: np.ndarray  # [B, 3] global orientation, axis-angle
    pose: np.ndarray  # [B, 45] absolute axis-angle pose
    trans: np.ndarray  # [B, 3] MANO translation


def grasp_energy(model: GraspModel, surface: ObjectSurface, out, angles: Tensor, goals: tuple[Tensor, Tensor],
                 table_z: float, settings: GraspSettings, ramp: float, lead: float) -> Tensor:  # -> [B]
    """Total grasp energy of a batch of posed hands (out: HandOutput, angles [B, 15, 3])."""
    w = settings.weights
    digit_w = torch.as_tensor(settings.digit_weights, dtype=torch.float32)
    dist, normal = surface.signed_distance(out.vertices)
    idx = model.digit_index
    touch, point, touch_normal = energy.digit_contacts(dist[:, idx], out.vertices[:, idx], normal[:, idx])
    return (w["contact"] * energy.contact(touch, digit_w)
            + ramp * w["penetration"] * energy.penetration(dist)
            + w["wrench"] * energy.wrench_residual(point, touch_normal, energy.engaged(touch), 0.05)
            + w["table"] * energy.below_table(out.vertices, table_z)
            + w["self"] * energy.self_collision(out.joints21[:, model.keypoints], model.digit_of)
            + w["prior"] * energy.pose_prior(angles, model.relaxed)
            + lead * w["guide"] * energy.guide(out.vertices[:, model.parts.pads], *goals))


def optimise(model: GraspModel, surface: ObjectSurface, placements: list[Placement], table_z: float,
             settings: GraspSettings) -> OptimResult:
    """Minimise the grasp energy from each placement, all in one batch."""
    def stack(key: str) -> Tensor:
        return torch.as_tensor(np.stack([getattr(p, key) for p in placements]), dtype=torch.float32)

    rot0, goals = stack("rot"), (stack("thumb_goal"), stack("fingers_goal"))
    omega = torch.zeros(len(placements), 3, requires_grad=True)
    trans = stack("trans").requires_grad_()
    z = model.unconstrained(np.repeat(open_angles()[None], len(placements), 0)).requires_grad_()
    opt = torch.optim.Adam([{"params": [omega], "lr": settings.lr_rot}, {"params": [trans], "lr": settings.lr_trans},
                            {"params": [z], "lr": settings.lr_pose}])
    decay = torch.optim.lr_scheduler.CosineAnnealingLR(opt, settings.steps, eta_min=0.05 * settings.lr_trans)
    for step in range(settings.steps):
        progress = step / max(1, settings.steps - 1)
        angles = model.angles(z)
        out = model.layer(axis_angle_to_matrix(omega) @ rot0, model.pose(angles), None, trans)
        total = grasp_energy(model, surface, out, angles, goals, table_z, settings,
                             ramp=settings.penetration_ramp ** (progress - 1.0),
                             lead=max(0.0, 1.0 - progress / settings.guide_until))
        opt.zero_grad()
        total.sum().backward()
        opt.step()
        decay.step()
    with torch.no_grad():
        rot = (axis_angle_to_matrix(omega) @ rot0).numpy().astype(np.float64)
        return OptimResult(rot=Rotation.from_matrix(rot).as_rotvec(),
                           pose=model.pose(model.angles(z)).numpy().astype(np.float64),
                           trans=trans.detach().numpy().astype(np.float64))
