"""Frozen-backbone features kept on disk between stages, variants and runs, keyed by a hash of the backbone
(its layout and weights) and of the images: every variant and seed that reads the same images with the same
frozen backbone computes them once. The cache only replays what the backbone computed, so outputs do not change;
delete the folder to reclaim the space."""

from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path

import torch
from torch import Tensor, nn

from pipeline.model.train import save_torch

log = logging.getLogger("grasplat.features")

CACHE_ENV = "GRASPLAT_FEATURE_CACHE"  # a folder; "off" computes every time
DEFAULT_DIR = Path(".cache") / "features"  # under the stage's working directory (git-ignored)


def cache_dir(base: Path) -> Path | None:
    """The feature cache folder: $GRASPLAT_FEATURE_CACHE, or base/.cache/features; None when it is "off"."""
    value = os.environ.get(CACHE_ENV, "")
    if value.lower() == "off":
        return None
    return Path(value) if value else base / DEFAULT_DIR


def _update(h: "hashlib._Hash", t: Tensor) -> None:
    t = t.detach().contiguous().cpu()
    h.update(f"{t.dtype}{tuple(t.shape)}".encode())
    h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")


def features_key(backbone: nn.Module, images: Tensor) -> str:  # images [N, 3, H, W]
    """A hex digest of the backbone's layout, its parameters and buffers, and the images."""
    h = hashlib.sha256(repr(backbone).encode())
    for name, t in sorted(backbone.state_dict().items()):
        h.update(name.encode())
        _update(h, t)
    _update(h, images)
    return h.hexdigest()


def _load(path: Path, count: int) -> Tensor | None:
    """The cached features, or None when the file is unreadable or not count rows of float32."""
    try:
        out = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # a damaged cache entry is recomputed, never trusted
        log.warning("feature cache %s unreadable (%s); recomputing", path, exc)
        return None
    if not isinstance(out, Tensor) or out.dtype != torch.float32 or len(out) != count:
        log.warning("feature cache %s holds something else; recomputing", path)
        return None
    return out


def cached_features(backbone: nn.Module, images: Tensor, folder: Path | None,  # images [N, 3, H, W]
                    compute) -> Tensor:  # -> [N, h, w, C]
    """compute(images)'s result, read from folder when this backbone has already seen these images, else
    computed and stored there (folder None: always computed)."""
    if folder is None:
        return compute(images)
    path = folder / f"{features_key(backbone, images)}.pt"
    if path.is_file() and (hit := _load(path, len(images))) is not None:
        log.info("backbone features of %d images from the cache (%s)", len(images), path.name[:12])
        return hit
    out = compute(images)
    save_torch(path, out)
    return out
