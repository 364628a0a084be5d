"""Loading DINOv2 weights from a local file: Meta's .pth, timm's or Hugging Face's safetensors layout.

Nothing is downloaded. .pth files are read with torch.load(weights_only=True) (tensors only, no
arbitrary unpickling); .safetensors with the safetensors library. Keys are mapped to Meta's names:
Hugging Face's `embeddings.*` / `encoder.layer.N.*` (both the separate query/key/value and the
q_proj/k_proj/v_proj spellings) and timm's (which has no mask token) load the same model.
"""

from __future__ import annotations

import re
from pathlib import Path

import torch
from torch import Tensor

from pipeline.model.vit import DinoV2, config_from_state


class CheckpointError(ValueError):
    """A file that is not a loadable DINOv2 checkpoint, with the reason."""


def read_state(path: Path) -> dict[str, Tensor]:
    """The tensors of a .pth/.pt or .safetensors file (a wrapping 'model'/'state_dict'/'teacher' dict unwrapped)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        if path.suffix == ".safetensors":
            from safetensors.torch import load_file

            state = load_file(str(path))
        else:
            state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch and safetensors raise many kinds; all mean "not readable"
        raise CheckpointError(f"{path}: cannot read checkpoint ({type(exc).__name__}: {exc})") from exc
    for key in ("model", "state_dict", "teacher"):
        if isinstance(state, dict) and isinstance(state.get(key), dict):
            state = state[key]
    if not isinstance(state, dict) or not all(isinstance(v, Tensor) for v in state.values()):
        raise CheckpointError(f"{path}: not a state dict of tensors")
    return state


def _from_hugging_face(state: dict[str, Tensor]) -> dict[str, Tensor]:
    names = {"embeddings.cls_token": "cls_token", "embeddings.mask_token": "mask_token",
             "embeddings.position_embeddings": "pos_embed", "embeddings.register_tokens": "register_tokens",
             "embeddings.patch_embeddings.projection.weight": "patch_embed.proj.weight",
             "embeddings.patch_embeddings.projection.bias": "patch_embed.proj.bias",
             "layernorm.weight": "norm.weight", "layernorm.bias": "norm.bias"}
    parts = {"norm1": "norm1", "norm2": "norm2", "mlp.fc1": "mlp.fc1", "mlp.fc2": "mlp.fc2",
             "attention.output.dense": "attn.proj", "attention.o_proj": "attn.proj",
             "layer_scale1.lambda1": "ls1.gamma", "layer_scale2.lambda1": "ls2.gamma"}
    qkv = {"attention.attention.query": 0, "attention.attention.key": 1, "attention.attention.value": 2,
           "attention.q_proj": 0, "attention.k_proj": 1, "attention.v_proj": 2}
    out, pieces = {}, {}
    for key, value in state.items():
        if key in names:
            out[names[key]] = value.reshape(1, -1) if key == "embeddings.mask_token" else value
            continue
        m = re.fullmatch(r"encoder\.layer\.(\d+)\.(.+)\.(weight|bias|lambda1)", key)
        if m is None:
            raise CheckpointError(f"unexpected Hugging Face key {key!r}")
        block, part, kind = m.groups()
        if part in qkv:
            pieces.setdefault((block, kind), [None] * 3)[qkv[part]] = value
        else:
            mapped = parts.get(f"{part}.{kind}" if kind == "lambda1" else part)
            if mapped is None:
                raise CheckpointError(f"unexpected Hugging Face key {key!r}")
            out[f"blocks.{block}.{mapped}" + ("" if kind == "lambda1" else f".{kind}")] = value
    for (block, kind), qkv_parts in pieces.items():
        out[f"blocks.{block}.attn.qkv.{kind}"] = torch.cat(qkv_parts)
    return out


def to_meta_layout(state: dict[str, Tensor]) -> dict[str, Tensor]:
    """A state dict in Meta's key names, whichever of the three layouts it came in."""
    state = {re.sub(r"^(module\.|backbone\.)", "", k): v for k, v in state.items()}
    if any(k.startswith("embeddings.") for k in state):
        state = _from_hugging_face(state)
    if "cls_token" not in state or "blocks.0.attn.qkv.weight" not in state:
        raise CheckpointError("not a DINOv2 ViT state dict (no cls_token or blocks.0.attn.qkv)")
    if "mask_token" not in state:  # timm drops it; it is unused for inference
        state["mask_token"] = torch.zeros(1, state["cls_token"].shape[-1])
    return state


def load_dinov2(path: Path, stride: int = 14) -> DinoV2:
    """The DINOv2 ViT in a checkpoint file, with the patch stride set (7 for the paper's denser features)."""
    state = to_meta_layout(read_state(path))
    model = DinoV2(config_from_state(state, stride))
    missing, unexpected = model.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise CheckpointError(f"{path}: keys do not match DINOv2 (missing {missing[:5]}, unexpected {unexpected[:5]})")
    return model.eval().requires_grad_(False)
