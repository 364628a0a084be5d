"""Image backbones: the frozen DINOv2 ViT from a local checkpoint, or a small trainable CNN without one.

The small backbone (used when no DINOv2 checkpoint is configured, e.g. the embedded default on a fresh
machine) is four 3 x 3 convolution stages with batch norm and ReLU, each halving the resolution, then a
1 x 1 projection: a 128 px image gives an 8 x 8 map (stride 16), or 16 x 16 with stride 8 (the last
stage keeps its resolution), mirroring the ViT's stride 14 / 7 ablation. It is trained with the head.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor, nn

from pipeline.model.checkpoints import CheckpointError, load_dinov2
from pipeline.model.denoiser import load_denoiser

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class SmallBackbone(nn.Module):
    """images [B, 3, H, W] in [0, 1] -> features [B, H / stride, W / stride, channels]."""

    def __init__(self, channels: int = 64, stride: int = 16) -> None:
        super().__init__()
        if stride not in (8, 16):
            raise ValueError(f"the small backbone's stride is 8 or 16, not {stride}")
        widths, layers, cin = (16, 32, 48, channels), [], 3
        for k, cout in enumerate(widths):
            step = 1 if (k == 3 and stride == 8) else 2
            layers += [nn.Conv2d(cin, cout, 3, stride=step, padding=1), nn.BatchNorm2d(cout), nn.ReLU()]
            cin = cout
        self.net = nn.Sequential(*layers, nn.Conv2d(cin, channels, 1))
        self.channels = channels

    def forward(self, images: Tensor) -> Tensor:
        return self.net(images).permute(0, 2, 3, 1)


class FrozenViT(nn.Module):
    """A DINOv2 ViT, frozen, fed ImageNet-normalised images: [B, 3, H, W] in [0, 1] -> [B, h, w, C]."""

    def __init__(self, vit: nn.Module, denoiser: nn.Module | None = None) -> None:
        super().__init__()
        self.vit = vit.eval().requires_grad_(False)
        self.denoiser = denoiser.eval().requires_grad_(False) if denoiser is not None else None
        self.channels = vit.config.dim
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN)[:, None, None], persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD)[:, None, None], persistent=False)

    def train(self, mode: bool = True) -> "FrozenViT":
        super().train(mode)
        self.vit.eval()  # frozen: never in training mode
        if self.denoiser is not None:
            self.denoiser.eval()
        return self

    @torch.no_grad()
    def forward(self, images: Tensor) -> Tensor:
        feats = self.vit((images - self.mean) / self.std)
        return self.denoiser(feats) if self.denoiser is not None else feats


@dataclass(frozen=True)
class BackboneChoice:
    """Which backbone a run uses, as the report names it."""

    kind: str  # "dinov2" | "small"
    frozen: bool
    description: str


def build_backbone(checkpoint: str | Path | None, stride: int,
                   denoiser: str | Path | None = None) -> tuple[nn.Module, BackboneChoice]:
    """The frozen DINOv2 of checkpoint (stride 7 or 14), with DVT's denoiser block when one is given, or the
    small trainable CNN (stride 8 or 16) without a checkpoint."""
    if checkpoint:
        vit = load_dinov2(Path(checkpoint), stride=stride)
        c = vit.config
        dvt = load_denoiser(Path(denoiser)) if denoiser else None
        if dvt is not None and dvt.block.norm1.weight.shape[0] != c.dim:
            raise CheckpointError(f"{denoiser}: a denoiser for width {dvt.block.norm1.weight.shape[0]}, not {c.dim}")
        extra = f", DVT denoiser from {denoiser}" if dvt is not None else ""
        return FrozenViT(vit, dvt), BackboneChoice("dinov2", True, f"DINOv2 ViT (dim {c.dim}, depth {c.depth}, "
                                                                   f"patch {c.patch}, stride {stride}) from "
                                                                   f"{checkpoint}{extra}")
    if denoiser:
        raise CheckpointError("a DVT denoiser needs a DINOv2 checkpoint to denoise")
    small_stride = 8 if stride <= 8 else 16
    return SmallBackbone(stride=small_stride), BackboneChoice(
        "small", False, f"small trainable CNN (4 conv stages, stride {small_stride}); no DINOv2 checkpoint given")
