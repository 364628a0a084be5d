"""A restricted unpickler: plain containers, numpy arrays and named stand-in classes only."""

from __future__ import annotations

import io
import pickle
from typing import Any, BinaryIO

import numpy as np
from numpy.lib import format as npy_format


class UnsafePickleError(ValueError):
    """A pickle that names a class or function outside the allow-list."""


_reconstruct = np.ndarray.__reduce__(np.zeros(1))[0]
_scalar = np.float64(0).__reduce__()[0]
_frombuffer = np.zeros(1).__reduce_ex__(5)[0]  # protocol 5 rebuilds arrays from out-of-band buffers


def _latin1_bytes(text: str, encoding: str = "latin1") -> bytes:
    """How protocol-2 pickles written by Python 3 spell bytes; only the latin-1 codec is accepted."""
    if encoding.replace("-", "").lower() != "latin1":
        raise UnsafePickleError(f"refused codec {encoding!r}")
    return text.encode("latin1")


NUMPY_GLOBALS: dict[tuple[str, str], Any] = {
    **{(m, "_reconstruct"): _reconstruct for m in ("numpy.core.multiarray", "numpy._core.multiarray")},
    **{(m, "scalar"): _scalar for m in ("numpy.core.multiarray", "numpy._core.multiarray")},
    **{(m, "_frombuffer"): _frombuffer for m in ("numpy.core.numeric", "numpy._core.numeric")},
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
    ("_codecs", "encode"): _latin1_bytes,
}


class RestrictedUnpickler(pickle.Unpickler):
    """Unpickler that resolves only the globals it is given; everything else is refused."""

    def __init__(self, file: BinaryIO, allowed: dict[tuple[str, str], Any], **kwargs: Any) -> None:
        super().__init__(file, **kwargs)
        self._allowed = allowed

    def find_class(self, module: str, name: str) -> Any:
        try:
            return self._allowed[(module, name)]
        except KeyError:
            raise UnsafePickleError(f"refused to load '{module}.{name}': not an allowed class") from None


def loads(data: bytes, allowed: dict[tuple[str, str], Any] | None = None, encoding: str = "ASCII") -> Any:
    """Unpickle bytes with only numpy arrays, plain containers and the extra allowed globals."""
    table = {**NUMPY_GLOBALS, **(allowed or {})}
    return RestrictedUnpickler(io.BytesIO(data), table, encoding=encoding).load()


def load_npy(path) -> Any:
    """Read an .npy file; an object array holding a pickle is unpickled with the restricted unpickler."""
    with open(path, "rb") as fh:
        version = npy_format.read_magic(fh)
        readers = {(1, 0): npy_format.read_array_header_1_0, (2, 0): npy_format.read_array_header_2_0}
        if version not in readers:
            raise ValueError(f"unsupported .npy format version {version}")
        dtype = readers[version](fh)[2]
        if not dtype.hasobject:
            fh.seek(0)
            return np.load(fh, allow_pickle=False)
        obj = loads(fh.read(), encoding="latin1")
    if isinstance(obj, np.ndarray) and obj.dtype.hasobject and obj.shape == ():
        return obj.item()
    return obj
