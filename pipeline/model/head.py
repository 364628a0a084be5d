"""The paper's regression head: positional encoding, encoder-decoder transformer, joint heatmaps with
learned sharpness, soft-argmax, and an MLP from the 2D joints and a global vector to MANO rotations
(continuous 6D) and a normalised wrist translation."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from pipeline.core.rotations import matrix_to_rotation_6d

JOINTS = 21


def positional_encoding_2d(h: int, w: int, dim: int, temperature: float = 10000.0) -> Tensor:  # -> [h, w, 2 dim]
    """DETR's sine encoding: dim channels for y, then dim for x (sin on even, cos on odd channels)."""
    i = torch.arange(dim)
    freq = temperature ** (2 * (i // 2) / dim)
    out = []
    for coord in (torch.arange(h, dtype=torch.float32)[:, None].expand(h, w),
                  torch.arange(w, dtype=torch.float32)[None, :].expand(h, w)):
        angle = coord[..., None] / freq
        out.append(torch.where(i % 2 == 0, torch.sin(angle), torch.cos(angle)))
    return torch.cat(out, -1)


def soft_argmax(maps: Tensor, beta: Tensor) -> tuple[Tensor, Tensor]:
    """Heatmaps softmax(beta_j M_j) [B, J, h, w] and their expected (u, v) = (column, row) [B, J, 2]."""
    b, j, h, w = maps.shape
    heat = torch.softmax(beta[None, :, None] * maps.reshape(b, j, h * w), -1).reshape(b, j, h, w)
    u = (heat.sum(2) * torch.arange(w, dtype=maps.dtype)).sum(-1)
    v = (heat.sum(3) * torch.arange(h, dtype=maps.dtype)).sum(-1)
    return heat, torch.stack([u, v], -1)


@dataclass(frozen=True)
class HeadConfig:
    """Widths of the head (the paper's are larger: these suit the embedded default on a CPU)."""

    d_model: int = 128
    heads: int = 4
    encoder_layers: int = 2
    decoder_layers: int = 2
    mlp_hidden: int = 256


@dataclass
class HeadOutput:
    wrist_6d: Tensor  # [B, 6]
    joints_6d: Tensor  # [B, 15, 6]
    transl_norm: Tensor  # [B, 3] normalised wrist translation
    joints2d: Tensor  # [B, 21, 2] image coordinates (x, y) over the image size, in [0, 1]
    heatmaps: Tensor  # [B, 21, h, w]


class GraspHead(nn.Module):
    """Features [B, h, w, C] -> HeadOutput."""

    def __init__(self, channels: int, c: HeadConfig = HeadConfig()) -> None:
        super().__init__()
        self.pe_dim = max(2, (channels // 2) // 2 * 2)  # the paper's D = floor(C / 2), even
        self.proj = nn.Linear(channels + 2 * self.pe_dim, c.d_model)
        layer = dict(d_model=c.d_model, nhead=c.heads, dim_feedforward=2 * c.d_model, dropout=0.0,
                     activation="gelu", batch_first=True, norm_first=True)  # pre-norm: stable without warm-up
        self.encoder = nn.TransformerEncoder(nn.TransformerEncoderLayer(**layer), c.encoder_layers,
                                             norm=nn.LayerNorm(c.d_model), enable_nested_tensor=False)
        self.decoder = nn.TransformerDecoder(nn.TransformerDecoderLayer(**layer), c.decoder_layers,
                                             norm=nn.LayerNorm(c.d_model))
        self.queries = nn.Parameter(0.02 * torch.randn(JOINTS + 1, c.d_model))  # 21 joints, then the global one
        self.beta = nn.Parameter(torch.ones(JOINTS))
        layers, width = [], JOINTS * 2 + c.d_model
        for _ in range(3):
            layers += [nn.Linear(width, c.mlp_hidden), nn.GELU()]
            width = c.mlp_hidden
        self.mlp = nn.Sequential(*layers, nn.Linear(width, 6 + 15 * 6 + 3))
        with torch.no_grad():  # start at the identity rotation: 6D (1, 0, 0, 0, 1, 0)
            self.mlp[-1].weight.mul_(0.01)
            self.mlp[-1].bias.copy_(torch.cat([torch.tensor([1.0, 0, 0, 0, 1, 0]).repeat(16), torch.zeros(3)]))

    @torch.no_grad()
    def start_at(self, rotations: Tensor) -> None:  # [16, 3, 3] wrist, then the 15 joints
        """Make the untrained head output these rotations (e.g. the training set's mean grasp) and the mean
        translation, as HMR starts from the mean body: training then learns residuals from there."""
        self.mlp[-1].bias.copy_(torch.cat([matrix_to_rotation_6d(rotations).reshape(-1), torch.zeros(3)]))

    def forward(self, feats: Tensor) -> HeadOutput:
        b, h, w, _ = feats.shape
        pe = positional_encoding_2d(h, w, self.pe_dim).to(feats)
        tokens = self.proj(torch.cat([feats, pe.expand(b, -1, -1, -1)], -1).reshape(b, h * w, -1))
        memory = self.encoder(tokens)
        out = self.decoder(self.queries.expand(b, -1, -1), memory)
        maps = torch.einsum("bjd,bpd->bjp", out[:, :JOINTS], memory).reshape(b, JOINTS, h, w) / math.sqrt(
            memory.shape[-1])
        heat, cells = soft_argmax(maps, self.beta)
        joints2d = (cells + 0.5) / torch.tensor([w, h], dtype=feats.dtype)  # cell centres over the map size
        y = self.mlp(torch.cat([joints2d.reshape(b, -1), out[:, JOINTS]], -1))
        return HeadOutput(wrist_6d=y[:, :6], joints_6d=y[:, 6:96].reshape(b, 15, 6), transl_norm=y[:, 96:],
                          joints2d=joints2d, heatmaps=heat)
