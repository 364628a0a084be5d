"""Writes pickles with the official MANO_RIGHT.pkl structure (chumpy objects, a CSC regressor)."""

from __future__ import annotations

import copyreg
import pickle
import sys
import types
from pathlib import Path
from unittest import mock

import numpy as np
import scipy.sparse


class Ch:
    """Pickles as chumpy.ch.Ch with chumpy's state layout, without chumpy installed."""

    def __init__(self, x: np.ndarray) -> None:
        self.x = x
        self._dirty_vars = {"x"}
        self._itr = None
        self._make_dense = False


Ch.__module__ = "chumpy.ch"


class SparseState:
    """Pickles as scipy's csc_matrix with the given state, which scipy itself would not build."""

    def __init__(self, state: dict) -> None:
        self.state = state

    def __reduce__(self) -> tuple:
        return (copyreg._reconstructor, (scipy.sparse.csc_matrix, object, None), self.state)


def mano_like_dict(asset) -> dict:
    """The entries of a MANO model file built from asset's arrays."""
    kintree = np.stack([np.where(asset.parents < 0, 2**32 - 1, asset.parents), np.arange(16)]).astype(np.int64)
    return {
        "v_template": asset.v_template, "f": asset.faces.astype(np.uint32), "weights": asset.weights,
        "shapedirs": Ch(asset.shapedirs), "posedirs": asset.posedirs, "kintree_table": kintree,
        "J_regressor": scipy.sparse.csc_matrix(asset.J_regressor), "J": asset.rest_joints(),
        "hands_components": asset.hands_components, "hands_mean": asset.hands_mean,
        "hands_coeffs": np.zeros((4, 45)), "bs_style": "lbs", "bs_type": "lrotmin",
    }


def write_mano_like_pickle(data: dict, path: Path, protocol: int = 2) -> Path:
    """Pickle data with an old protocol, as the Python 2 era model files are."""
    chumpy, chumpy_ch = types.ModuleType("chumpy"), types.ModuleType("chumpy.ch")
    chumpy_ch.Ch = Ch
    with mock.patch.dict(sys.modules, {"chumpy": chumpy, "chumpy.ch": chumpy_ch}):
        Path(path).write_bytes(pickle.dumps(data, protocol=protocol))
    return Path(path)
