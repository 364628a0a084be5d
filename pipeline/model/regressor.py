"""The grasp regressor: backbone features -> head -> MANO rotations and a de-normalised translation."""

from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor, nn

from pipeline.core.rotations import rotation_6d_to_matrix
from pipeline.model.head import GraspHead, HeadConfig


@dataclass
class Prediction:
    """A batch of predicted grasps in the input camera's frame."""

    wrist_rot: Tensor  # [B, 3, 3]
    joint_rots: Tensor  # [B, 15, 3, 3] absolute joint rotations (hands_mean included)
    transl: Tensor  # [B, 3] MANO translation, metres
    transl_norm: Tensor  # [B, 3] as the network output it
    joints2d: Tensor  # [B, 21, 2] image coordinates over the image size, in [0, 1]


class GraspRegressor(nn.Module):
    """backbone (frozen or trainable) + head; translation de-normalised with the training split's statistics."""

    def __init__(self, backbone: nn.Module, head: HeadConfig, transl_mean: Tensor, transl_std: Tensor) -> None:
        super().__init__()
        self.backbone = backbone
        self.head = GraspHead(backbone.channels, head)
        self.register_buffer("transl_mean", transl_mean.clone())
        self.register_buffer("transl_std", transl_std.clone())

    def from_features(self, feats: Tensor) -> Prediction:  # [B, h, w, C]
        out = self.head(feats)
        return Prediction(wrist_rot=rotation_6d_to_matrix(out.wrist_6d),
                          joint_rots=rotation_6d_to_matrix(out.joints_6d),
                          transl=out.transl_norm * self.transl_std + self.transl_mean, transl_norm=out.transl_norm,
                          joints2d=out.joints2d)

    def learned_state(self) -> dict[str, Tensor]:
        """The state dict without a frozen backbone's weights (those come from its checkpoint)."""
        frozen = not any(p.requires_grad for p in self.backbone.parameters())
        return {k: v for k, v in self.state_dict().items() if not (frozen and k.startswith("backbone."))}

    def load_learned_state(self, state: dict[str, Tensor]) -> None:
        """Load what learned_state saved; every learned key must be there (ValueError otherwise)."""
        missing = sorted(set(self.learned_state()) - set(state))
        unexpected = sorted(set(state) - set(self.state_dict()))
        if missing or unexpected:
            raise ValueError(f"the saved weights do not fit this model (missing {missing[:3]}, unexpected "
                             f"{unexpected[:3]}): trained with another backbone or head?")
        self.load_state_dict(state, strict=False)

    def forward(self, images: Tensor, features: bool = False) -> Prediction:  # [B, 3, S, S] in [0, 1]
        """The grasps of images, or of backbone features [B, h, w, C] already computed (features)."""
        return self.from_features(images if features else self.backbone(images))
