"""Safe loading of the official MANO_RIGHT.pkl: no chumpy, no scipy, no arbitrary classes."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.core import safe_pickle
from pipeline.hand.asset import HandAsset, HandAssetError, load_npz, save_npz

MANO_TIP_VERTICES = (745, 317, 444, 556, 673)  # thumb, index, middle, ring, pinky (manopth's choice)


class _ChumpyArray:
    """Stand-in for chumpy.ch.Ch: keeps the pickled state, whose 'x' is the array."""

    def __setstate__(self, state: dict) -> None:
        self.state = state


class _SparseCSC:
    """Stand-in for scipy's csc_matrix: keeps data, indices, indptr and shape."""

    def __setstate__(self, state: dict) -> None:
        self.state = state


def _reconstructor(cls: type, base: type, state: Any) -> Any:
    if cls not in (_ChumpyArray, _SparseCSC) or base is not object:
        raise safe_pickle.UnsafePickleError(f"refused to rebuild {cls!r}")
    return object.__new__(cls)


_MANO_GLOBALS = {
    ("chumpy.ch", "Ch"): _ChumpyArray,
    **{(m, "csc_matrix"): _SparseCSC for m in ("scipy.sparse.csc", "scipy.sparse._csc")},
    **{(m, "_reconstructor"): _reconstructor for m in ("copy_reg", "copyreg")},
    **{(m, "object"): object for m in ("__builtin__", "builtins")},
    **{(m, "set"): set for m in ("__builtin__", "builtins")},
}


def _plain(value: Any, key: str) -> Any:
    """Replace stand-ins by dense numpy arrays."""
    if isinstance(value, _ChumpyArray):
        if "x" not in value.state:
            raise HandAssetError(f"chumpy object '{key}' has no array value")
        return np.asarray(value.state["x"])
    if isinstance(value, _SparseCSC):
        st = value.state
        shape = tuple(st.get("_shape", st.get("shape", ())))
        data, indices, indptr = (np.asarray(st[k]) for k in ("data", "indices", "indptr"))
        dense = np.zeros(shape)
        cols = np.repeat(np.arange(shape[1]), np.diff(indptr))
        np.add.at(dense, (indices, cols), data)
        return dense
    return value


def read_mano_pickle(path: Path) -> dict[str, Any]:
    """The MANO pickle's entries as plain numpy arrays and strings."""
    raw = safe_pickle.loads(Path(path).read_bytes(), _MANO_GLOBALS, encoding="latin1")
    if not isinstance(raw, dict):
        raise HandAssetError(f"{path}: expected a dict of model arrays, found {type(raw).__name__}")
    return {str(k): _plain(v, str(k)) for k, v in raw.items()}


def mano_asset(data: dict[str, Any], name: str) -> HandAsset:
    """A HandAsset from the entries of a MANO model file."""
    missing = {"v_template", "f", "J_regressor", "weights", "shapedirs", "posedirs", "kintree_table",
               "hands_mean", "hands_components"} - set(data)
    if missing:
        raise HandAssetError(f"{name}: missing {sorted(missing)}")
    parents = np.asarray(data["kintree_table"], dtype=np.int64)[0].copy()
    parents[0] = -1
    return HandAsset(
        name=name, v_template=np.asarray(data["v_template"], np.float64), faces=np.asarray(data["f"], np.int64),
        J_regressor=np.asarray(data["J_regressor"], np.float64), weights=np.asarray(data["weights"], np.float64),
        shapedirs=np.asarray(data["shapedirs"], np.float64), posedirs=np.asarray(data["posedirs"], np.float64),
        parents=parents, hands_mean=np.asarray(data["hands_mean"], np.float64).reshape(-1),
        hands_components=np.asarray(data["hands_components"], np.float64),
        tip_vertices=np.array(MANO_TIP_VERTICES))


def load_mano(path: Path, cache: bool = False) -> HandAsset:
    """Load a user's MANO_RIGHT.pkl; with cache, keep a pickle-free .npz beside it for later loads."""
    path = Path(path)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    cached = path.with_name(f"{path.stem}.{digest}.grasplat.npz")
    if cache and cached.exists():
        return load_npz(cached)
    asset = mano_asset(read_mano_pickle(path), f"mano:{path.name}")
    if cache:
        save_npz(asset, cached)
    return asset
