"""Safe loading of the official MANO_RIGHT.pkl: no chumpy, no scipy, no arbitrary classes."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.core import safe_pickle
from pipeline.hand.asset import HandAsset, HandAssetError, load_npz, save_npz

MANO_TIP_VERTICES = (745, 317, 444, 556, 673)  # thumb, index, middle, ring, pinky (manopth's choice)


class _ChumpyArray(safe_pickle.StandIn):
    """Stand-in for chumpy.ch.Ch: keeps the pickled state, whose 'x' is the array."""


class _SparseCSC(safe_pickle.StandIn):
    """Stand-in for scipy's csc_matrix: keeps data, indices, indptr and shape."""


def _reconstructor(cls: Any, base: Any, state: Any) -> Any:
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


MAX_SPARSE_CELLS = 10_000_000  # a dense J_regressor of MANO is 16 x 778


def _plain(value: Any, key: str) -> Any:
    """Replace stand-ins by dense numpy arrays."""
    if isinstance(value, _ChumpyArray):
        if not isinstance(value.state, dict) or "x" not in value.state:
            raise HandAssetError(f"chumpy object '{key}' has no array value")
        return np.asarray(value.state["x"])
    if isinstance(value, _SparseCSC):
        return _dense(value.state, key)
    return value


def _dense(st: Any, key: str) -> np.ndarray:
    """A pickled csc_matrix's state as a dense array, once its shape and indices are checked."""
    if not isinstance(st, dict) or not {"data", "indices", "indptr"} <= set(st):
        raise HandAssetError(f"sparse matrix '{key}' lacks data, indices or indptr")
    shape = st.get("_shape", st.get("shape"))
    if not (isinstance(shape, tuple) and len(shape) == 2 and all(isinstance(n, int) and n >= 0 for n in shape)
            and shape[0] * shape[1] <= MAX_SPARSE_CELLS):
        raise HandAssetError(f"sparse matrix '{key}' declares shape {shape!r} (two sizes, at most "
                             f"{MAX_SPARSE_CELLS} cells)")
    data, indices, indptr = (np.asarray(st[k]).reshape(-1) for k in ("data", "indices", "indptr"))
    ok = (len(indptr) == shape[1] + 1 and len(indices) == len(data) and indptr[0] == 0
          and indptr[-1] == len(data) and bool(np.all(np.diff(indptr) >= 0))
          and bool(np.all((indices >= 0) & (indices < shape[0]))))
    if not ok:
        raise HandAssetError(f"sparse matrix '{key}': indices or indptr do not fit its shape {shape}")
    dense = np.zeros(shape)
    cols = np.repeat(np.arange(shape[1]), np.diff(indptr))
    np.add.at(dense, (indices.astype(np.int64), cols), data.astype(np.float64))
    return dense


def read_mano_pickle(path: Path) -> dict[str, Any]:
    """The MANO pickle's entries as plain numpy arrays and strings; any refusal or corruption names the file."""
    try:
        raw = safe_pickle.loads(Path(path).read_bytes(), _MANO_GLOBALS, encoding="latin1")
    except safe_pickle.UnsafePickleError as exc:
        raise HandAssetError(f"{path}: unsafe pickle: {exc}") from None
    except Exception as exc:  # truncated, empty or text files fail inside pickle in many ways
        raise HandAssetError(f"{path}: not a readable pickle ({type(exc).__name__}: {exc})".splitlines()[0]) from None
    if not isinstance(raw, dict):
        raise HandAssetError(f"{path}: expected a dict of model arrays, found {type(raw).__name__}")
    try:
        return {str(k): _plain(v, str(k)) for k, v in raw.items()}
    except HandAssetError as exc:
        raise HandAssetError(f"{path}: {exc}") from None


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
