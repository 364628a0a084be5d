"""DINOv2's vision transformer, written to load the official weights key for key, with a reducible stride.

The architecture follows Meta's dinov2 code: a 14 x 14 patch convolution (its stride configurable: 7 gives
the paper's denser features), a class token, optional register tokens, learned position embeddings
resampled bicubically to the feature grid (Meta's 0.1 offset), pre-norm blocks with LayerScale, and a
final LayerNorm (eps 1e-6). The forward pass returns the normalised patch tokens as a feature map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor, nn

HEADS_BY_DIM = {384: 6, 768: 12, 1024: 16, 1536: 24}  # ViT-S, B, L, g /14


@dataclass(frozen=True)
class ViTConfig:
    """Sizes of a DINOv2 ViT; pos_grid is the side of the checkpoint's position-embedding grid."""

    dim: int = 384
    depth: int = 12
    heads: int = 6
    mlp_dim: int = 1536
    patch: int = 14
    stride: int = 14
    pos_grid: int = 37
    registers: int = 0


class Block(nn.Module):
    """Pre-norm attention and MLP with LayerScale (or without, as DVT's denoiser block), Meta's/timm's names."""

    def __init__(self, c: ViTConfig, layer_scale: bool = True) -> None:
        super().__init__()
        self.heads = c.heads
        self.norm1, self.norm2 = nn.LayerNorm(c.dim, eps=1e-6), nn.LayerNorm(c.dim, eps=1e-6)
        self.attn = nn.Module()
        self.attn.qkv, self.attn.proj = nn.Linear(c.dim, 3 * c.dim), nn.Linear(c.dim, c.dim)
        self.mlp = nn.Module()
        self.mlp.fc1, self.mlp.fc2 = nn.Linear(c.dim, c.mlp_dim), nn.Linear(c.mlp_dim, c.dim)
        self.ls1, self.ls2 = nn.Module(), nn.Module()
        if layer_scale:
            self.ls1.gamma, self.ls2.gamma = nn.Parameter(torch.ones(c.dim)), nn.Parameter(torch.ones(c.dim))
        else:
            self.ls1.register_buffer("gamma", torch.ones(c.dim), persistent=False)
            self.ls2.register_buffer("gamma", torch.ones(c.dim), persistent=False)

    def forward(self, x: Tensor) -> Tensor:  # [B, T, D] -> [B, T, D]
        b, t, d = x.shape
        q, k, v = self.attn.qkv(self.norm1(x)).reshape(b, t, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        attn = nn.functional.scaled_dot_product_attention(q, k, v).transpose(1, 2).reshape(b, t, d)
        x = x + self.ls1.gamma * self.attn.proj(attn)
        return x + self.ls2.gamma * self.mlp.fc2(nn.functional.gelu(self.mlp.fc1(self.norm2(x))))


class DinoV2(nn.Module):
    """The ViT; forward(images [B, 3, H, W], ImageNet-normalised) -> patch features [B, h, w, D]."""

    def __init__(self, c: ViTConfig) -> None:
        super().__init__()
        self.config = c
        self.patch_embed = nn.Module()
        self.patch_embed.proj = nn.Conv2d(3, c.dim, c.patch, stride=c.stride)
        self.cls_token = nn.Parameter(torch.zeros(1, 1, c.dim))
        self.pos_embed = nn.Parameter(torch.zeros(1, 1 + c.pos_grid ** 2, c.dim))
        self.mask_token = nn.Parameter(torch.zeros(1, c.dim))
        if c.registers:
            self.register_tokens = nn.Parameter(torch.zeros(1, c.registers, c.dim))
        self.blocks = nn.ModuleList(Block(c) for _ in range(c.depth))
        self.norm = nn.LayerNorm(c.dim, eps=1e-6)

    def grid(self, height: int, width: int) -> tuple[int, int]:
        """Feature-map size (h, w) for an image size."""
        c = self.config
        return (height - c.patch) // c.stride + 1, (width - c.patch) // c.stride + 1

    def position_embeddings(self, h: int, w: int) -> Tensor:  # -> [1, 1 + h w, D]
        """The checkpoint's embeddings resampled to an h x w grid (bicubic, Meta's 0.1 offset)."""
        cls_pos, patch_pos = self.pos_embed[:, :1], self.pos_embed[:, 1:]
        m = self.config.pos_grid
        if (h, w) == (m, m):
            return self.pos_embed
        grid = patch_pos.reshape(1, m, m, -1).permute(0, 3, 1, 2)
        grid = nn.functional.interpolate(grid, scale_factor=((h + 0.1) / m, (w + 0.1) / m), mode="bicubic")
        return torch.cat([cls_pos, grid[:, :, :h, :w].permute(0, 2, 3, 1).reshape(1, h * w, -1)], 1)

    def forward(self, images: Tensor) -> Tensor:
        h, w = self.grid(images.shape[2], images.shape[3])
        x = self.patch_embed.proj(images).flatten(2).transpose(1, 2)  # [B, h w, D]
        x = torch.cat([self.cls_token.expand(len(x), -1, -1), x], 1) + self.position_embeddings(h, w)
        skip = 1
        if self.config.registers:
            x = torch.cat([x[:, :1], self.register_tokens.expand(len(x), -1, -1), x[:, 1:]], 1)
            skip += self.config.registers
        for block in self.blocks:
            x = block(x)
        return self.norm(x)[:, skip:].reshape(len(x), h, w, -1)


def config_from_state(state: dict[str, Tensor], stride: int) -> ViTConfig:
    """The ViTConfig that a Meta-layout state dict was trained with (sizes read off its tensors)."""
    dim = state["cls_token"].shape[-1]
    if dim not in HEADS_BY_DIM:
        raise ValueError(f"unknown DINOv2 width {dim}; expected one of {sorted(HEADS_BY_DIM)}")
    depth = 1 + max(int(k.split(".")[1]) for k in state if k.startswith("blocks."))
    grid = math.isqrt(state["pos_embed"].shape[1] - 1)
    return ViTConfig(dim=dim, depth=depth, heads=HEADS_BY_DIM[dim], mlp_dim=state["blocks.0.mlp.fc1.weight"].shape[0],
                     patch=state["patch_embed.proj.weight"].shape[-1], stride=stride, pos_grid=grid,
                     registers=state["register_tokens"].shape[1] if "register_tokens" in state else 0)
