"""DVT's denoiser (Yang et al., "Denoising Vision Transformers", ECCV 2024): one pre-norm transformer block,
with learned position embeddings, applied to a frozen ViT's patch features to remove their positional
artefacts. Loads the released checkpoints (timm Block names under `denoiser.`, optionally followed by a
LayerNorm as `denoiser.1.`; `pos_embed` [1, h w, C]); keys of a bundled ViT (`vit.`) are ignored."""

from __future__ import annotations

import math
from pathlib import Path

import torch
from torch import Tensor, nn

from pipeline.model.checkpoints import CheckpointError, read_state
from pipeline.model.vit import Block, ViTConfig


class Denoiser(nn.Module):
    """features [B, h, w, C] -> denoised features [B, h, w, C]."""

    def __init__(self, dim: int, pos_grid: tuple[int, int] | None, final_norm: bool = False) -> None:
        super().__init__()
        self.block = Block(ViTConfig(dim=dim, heads=dim // 64, mlp_dim=4 * dim), layer_scale=False)
        self.norm = nn.LayerNorm(dim, eps=1e-6) if final_norm else nn.Identity()
        self.pos_grid = pos_grid
        self.pos_embed = nn.Parameter(torch.zeros(1, math.prod(pos_grid), dim)) if pos_grid else None

    def position_embeddings(self, h: int, w: int) -> Tensor:  # -> [1, h w, C]
        """The learned embeddings resampled to h x w (bicubic with antialiasing, as timm's resample_abs_pos_embed)."""
        gh, gw = self.pos_grid
        if (h, w) == (gh, gw):
            return self.pos_embed
        grid = self.pos_embed.reshape(1, gh, gw, -1).permute(0, 3, 1, 2)
        grid = nn.functional.interpolate(grid, size=(h, w), mode="bicubic", antialias=True, align_corners=False)
        return grid.permute(0, 2, 3, 1).reshape(1, h * w, -1)

    def forward(self, feats: Tensor) -> Tensor:
        b, h, w, c = feats.shape
        x = feats.reshape(b, h * w, c)
        if self.pos_embed is not None:
            x = x + self.position_embeddings(h, w)
        return self.norm(self.block(x)).reshape(b, h, w, c)


def load_denoiser(path: Path) -> Denoiser:
    """The DVT denoiser in a checkpoint file (.pth or .safetensors)."""
    state = {k.removeprefix("module."): v for k, v in read_state(path).items() if not k.startswith("vit.")}
    if "denoiser.0.norm1.weight" in state:  # Sequential(block, LayerNorm)
        state = {k.replace("denoiser.0.", "block.").replace("denoiser.1.", "norm."): v for k, v in state.items()}
    else:
        state = {k.replace("denoiser.", "block."): v for k, v in state.items()}
    if "block.norm1.weight" not in state:
        raise CheckpointError(f"{path}: not a DVT denoiser (no denoiser.norm1.weight)")
    dim = state["block.norm1.weight"].shape[0]
    pos = state.get("pos_embed")
    side = math.isqrt(pos.shape[1]) if pos is not None else 0
    if pos is not None and side * side != pos.shape[1]:
        raise CheckpointError(f"{path}: pos_embed of {pos.shape[1]} tokens is not a square grid")
    model = Denoiser(dim, (side, side) if pos is not None else None, final_norm="norm.weight" in state)
    missing, unexpected = model.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise CheckpointError(f"{path}: keys do not match DVT's denoiser (missing {missing[:5]}, "
                              f"unexpected {unexpected[:5]})")
    return model.eval().requires_grad_(False)
