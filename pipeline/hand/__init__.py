"""Hand models: the MANO layer, the user's MANO file, and the openly generated hand asset."""

from __future__ import annotations

from pathlib import Path

from pipeline.hand.asset import HandAsset, HandAssetError, load_npz
from pipeline.hand.layer import HandLayer, HandOutput


def load_hand(path: str | Path | None, cache: bool = False) -> HandAsset:
    """The hand model at path (MANO .pkl or grasplat .npz), or the open asset when path is empty."""
    if not path:
        from pipeline.hand.open_asset import build_open_asset

        return build_open_asset()
    path = Path(path)
    if not path.is_file():
        raise HandAssetError(f"hand model file not found: {path}")
    if path.suffix == ".npz":
        return load_npz(path)
    from pipeline.hand.mano_file import load_mano

    return load_mano(path, cache=cache)


__all__ = ["HandAsset", "HandAssetError", "HandLayer", "HandOutput", "load_hand"]
