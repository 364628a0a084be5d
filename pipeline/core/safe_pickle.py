"""A restricted, memory-safe unpickler: plain containers, numeric numpy arrays and named stand-in classes only.

No numpy callable is ever handed to the pickle machine: numpy's globals resolve to stand-ins that record what the
file asks for, and every array is built afterwards with np.frombuffer from a plain numeric dtype, once its shape
and payload length have been checked. So a crafted dtype or array state (an object field over an integer, a shape
past its data) is refused with a message instead of reaching numpy's __setstate__."""

from __future__ import annotations

import io
import math
import pickle
from typing import Any, BinaryIO

import numpy as np
from numpy.lib import format as npy_format

NUMERIC_DTYPES = frozenset({"b1", "i1", "u1", "i2", "u2", "i4", "u4", "i8", "u8", "f4", "f8"})
MAX_NDIM = 32


class UnsafePickleError(ValueError):
    """A pickle that names a class or function outside the allow-list, or builds something it may not."""


class StandIn:
    """Base of the stand-in classes a caller allows: keeps the pickled state (its arrays built after loading)."""

    def __setstate__(self, state: Any) -> None:
        self.state = state


class _Dtype:
    """What the file asks numpy.dtype for: a numeric or object type code and a byte order."""

    code, order = "", "="  # what an instance made without __init__ (pickle's NEWOBJ) holds: refused when used

    def __init__(self, code: Any, align: Any = False, copy: Any = True) -> None:
        if not isinstance(code, str) or not (code in NUMERIC_DTYPES or code in ("O4", "O8")):
            raise UnsafePickleError(f"refused dtype {code!r}: only {', '.join(sorted(NUMERIC_DTYPES))} and objects")
        self.code = code

    def __setstate__(self, state: Any) -> None:
        if not isinstance(state, tuple) or len(state) < 5 or any(s is not None for s in state[2:5]):
            raise UnsafePickleError("refused dtype state: structured and subarray dtypes are not allowed")
        if state[1] not in ("<", ">", "=", "|"):
            raise UnsafePickleError(f"refused dtype byte order {state[1]!r}")
        self.order = state[1]

    @property
    def is_object(self) -> bool:
        return self.code.startswith("O")

    def numpy(self) -> np.dtype:
        if self.code not in NUMERIC_DTYPES:
            raise UnsafePickleError(f"refused dtype {self.code!r}")
        dtype = np.dtype(self.code)
        return dtype.newbyteorder(self.order) if self.order in "<>" else dtype


class _NdarrayClass:
    """Stands for numpy.ndarray as the first argument of _reconstruct."""


class _Array:
    """An array the file describes; its shape, type and payload are checked when the state arrives."""

    shape: tuple[int, ...] | None = None
    dtype: _Dtype | None = None
    fortran = False
    payload: Any = None

    def __setstate__(self, state: Any) -> None:
        if isinstance(state, tuple) and len(state) == 5:
            state = state[1:]
        if not isinstance(state, tuple) or len(state) != 4:
            raise UnsafePickleError("refused array state: not (shape, dtype, fortran, data)")
        shape, dtype, fortran, payload = state
        self.shape, self.dtype, self.fortran = _checked_shape(shape), dtype, bool(fortran)
        if not isinstance(dtype, _Dtype):
            raise UnsafePickleError("refused array state: its dtype is not a numpy dtype")
        self.payload = _checked_payload(self.shape, dtype, payload)


def _checked_shape(shape: Any) -> tuple[int, ...]:
    if not isinstance(shape, tuple) or len(shape) > MAX_NDIM or \
            not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape):
        raise UnsafePickleError(f"refused array shape {shape!r}")
    return shape


def _checked_payload(shape: tuple[int, ...], dtype: _Dtype, payload: Any) -> Any:
    """The payload as bytes (or a list for an object array) when its length matches the shape exactly."""
    count = math.prod(shape)
    if dtype.is_object:
        if not isinstance(payload, list) or len(payload) != count:
            raise UnsafePickleError(f"refused object array: {count} items declared, payload does not match")
        return payload
    if isinstance(payload, str):
        payload = payload.encode("latin1")  # Python 2 pickles read with encoding='latin1'
    if not isinstance(payload, (bytes, bytearray)):
        raise UnsafePickleError(f"refused array payload of type {type(payload).__name__}")
    needed = count * dtype.numpy().itemsize
    if len(payload) != needed:
        raise UnsafePickleError(f"refused array: shape {shape} of {dtype.code} needs {needed} bytes, "
                                f"the file holds {len(payload)}")
    return bytes(payload)


def _reconstruct(cls: Any, shape: Any, typecode: Any) -> _Array:
    if cls is not _NdarrayClass:
        raise UnsafePickleError(f"refused to reconstruct {cls!r} as an array")
    return _Array()


def _scalar(dtype: Any, payload: Any = None) -> Any:
    if not isinstance(dtype, _Dtype) or dtype.is_object:
        raise UnsafePickleError("refused scalar: not a numeric dtype")
    return _frombuffer(_checked_payload((), dtype, payload), dtype, (), "C")[()]


def _frombuffer(buffer: Any, dtype: Any, shape: Any, order: Any) -> np.ndarray:
    """Protocol 5's array rebuild, checked like every other array."""
    if not isinstance(dtype, _Dtype) or dtype.is_object:
        raise UnsafePickleError("refused buffer array: not a numeric dtype")
    payload = _checked_payload(_checked_shape(shape), dtype, bytes(memoryview(buffer)))
    flat = np.frombuffer(payload, dtype=dtype.numpy()).copy()
    return flat.reshape(shape, order="F" if order == "F" else "C")


def _latin1_bytes(text: str, encoding: str = "latin1") -> bytes:
    """How protocol-2 pickles written by Python 3 spell bytes; only the latin-1 codec is accepted."""
    if not isinstance(text, str) or not isinstance(encoding, str) or encoding.replace("-", "").lower() != "latin1":
        raise UnsafePickleError(f"refused codec {encoding!r}")
    return text.encode("latin1")


def _empty_bytes(*args: Any) -> bytes:
    """How protocol-2 pickles written by Python 3 spell b"" (bytes() with no argument; bytes(n) would allocate n)."""
    if args:
        raise UnsafePickleError("refused bytes() with arguments")
    return b""


NUMPY_GLOBALS: dict[tuple[str, str], Any] = {
    **{(m, "_reconstruct"): _reconstruct for m in ("numpy.core.multiarray", "numpy._core.multiarray")},
    **{(m, "scalar"): _scalar for m in ("numpy.core.multiarray", "numpy._core.multiarray")},
    **{(m, "_frombuffer"): _frombuffer for m in ("numpy.core.numeric", "numpy._core.numeric")},
    ("numpy", "ndarray"): _NdarrayClass,
    ("numpy", "dtype"): _Dtype,
    ("_codecs", "encode"): _latin1_bytes,
    **{(m, "bytes"): _empty_bytes for m in ("__builtin__", "builtins")},
}

MAX_DEPTH = 64
MAX_ELEMENTS = 1 << 24  # array elements and container items, every shared reference counted again


class _Resolver:
    """Replaces the stand-ins by the arrays they describe, keeping shared references shared; refuses cycles, deep
    nesting and structures whose expanded size (what np.asarray of it would allocate) passes max_elements."""

    def __init__(self, max_elements: int) -> None:
        self.max_elements = max_elements
        self.done: dict[int, tuple[Any, int]] = {}  # id -> (resolved value, expanded size)
        self.active: set[int] = set()

    def __call__(self, value: Any, depth: int = 0, top: bool = False) -> tuple[Any, int]:
        if isinstance(value, (str, bytes, bool, int, float, complex, type(None), np.generic)):
            return value, 1
        if isinstance(value, np.ndarray):
            return value, max(1, value.size)
        key = id(value)
        if key in self.done:
            return self.done[key]
        if key in self.active:
            raise UnsafePickleError("refused: a container that contains itself")
        if depth > MAX_DEPTH:
            raise UnsafePickleError(f"refused: containers nested more than {MAX_DEPTH} deep")
        self.active.add(key)
        result = self._build(value, depth + 1, top)
        self.active.discard(key)
        if result[1] > self.max_elements:
            raise UnsafePickleError(f"refused: expands to more than {self.max_elements} elements")
        self.done[key] = result
        return result

    def _items(self, values: Any, depth: int) -> tuple[list, int]:
        out, total = [], 1
        for v in values:
            resolved, size = self(v, depth)
            out.append(resolved)
            total += size
            if total > self.max_elements:
                raise UnsafePickleError(f"refused: expands to more than {self.max_elements} elements")
        return out, total

    def _build(self, value: Any, depth: int, top: bool) -> tuple[Any, int]:
        if isinstance(value, _Array):
            return self._array(value, depth, top)
        if isinstance(value, dict):
            if not all(isinstance(k, (str, bytes, bool, int, float, type(None))) for k in value):
                raise UnsafePickleError("refused: a dict key that is not a string or a number")
            items, total = self._items(value.values(), depth)
            return dict(zip(value.keys(), items, strict=True)), total
        if isinstance(value, (list, tuple, set, frozenset)):
            items, total = self._items(value, depth)
            return (items if isinstance(value, list) else type(value)(items)), total
        if isinstance(value, StandIn):
            value.state, total = self(getattr(value, "state", None), depth)
            return value, total
        raise UnsafePickleError(f"refused a {type(value).__name__} outside an array")

    def _array(self, a: _Array, depth: int, top: bool) -> tuple[np.ndarray, int]:
        if a.payload is None or a.dtype is None or a.shape is None:
            raise UnsafePickleError("refused an array without its state")
        order = "F" if a.fortran else "C"
        if not a.dtype.is_object:
            flat = np.frombuffer(a.payload, dtype=a.dtype.numpy()).copy()
            return flat.reshape(a.shape, order=order), max(1, flat.size)
        if not top:
            raise UnsafePickleError("refused an object array inside another container")
        items, total = self._items(a.payload, depth)
        out = np.empty(len(items), dtype=object)
        for i, item in enumerate(items):
            out[i] = item
        return out.reshape(a.shape, order=order), total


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


def loads(data: bytes, allowed: dict[tuple[str, str], Any] | None = None, encoding: str = "ASCII",
          max_elements: int = MAX_ELEMENTS) -> Any:
    """Unpickle bytes into plain containers, numeric numpy arrays and the allowed stand-ins (StandIn subclasses)."""
    table = {**NUMPY_GLOBALS, **(allowed or {})}
    raw = RestrictedUnpickler(io.BytesIO(data), table, encoding=encoding).load()
    return _Resolver(max_elements)(raw, top=True)[0]


def load_npy(path, max_elements: int = MAX_ELEMENTS) -> Any:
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
        obj = loads(fh.read(), encoding="latin1", max_elements=max_elements)
    if isinstance(obj, np.ndarray) and obj.dtype.hasobject and obj.shape == ():
        return obj.item()
    return obj
