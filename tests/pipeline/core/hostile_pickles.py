"""Pickles that use only allow-listed numpy globals to ask numpy for memory-unsafe or expanding objects."""

from __future__ import annotations

import copyreg

import numpy as np

_RECONSTRUCT = np.ndarray.__reduce__(np.zeros(1))[0]
_SCALAR = np.float64(0).__reduce__()[0]


class Crafted:
    """Pickles as the reduce tuple it is given (what a hand-written opcode stream could hold)."""

    def __init__(self, reduced: tuple) -> None:
        self.reduced = reduced

    def __reduce__(self) -> tuple:
        return self.reduced


class NewDtype:
    """Pickles as numpy.dtype made by NEWOBJ (its __new__ alone, no arguments, no __init__)."""

    @property
    def __class__(self):  # noqa: D401 - pickle checks that NEWOBJ's class is the object's
        return np.dtype

    def __reduce__(self) -> tuple:
        return (copyreg.__newobj__, (np.dtype,))


def dtype(code: str, state: tuple) -> Crafted:
    return Crafted((np.dtype, (code, False, True), state))


def array(shape, dt, payload, version: int = 1) -> Crafted:
    state = (version, shape, dt, False, payload) if version else (shape, dt, False, payload)
    return Crafted((_RECONSTRUCT, (np.ndarray, (0,), b"b"), state))


def _nested(levels: int, fanout: int) -> list:
    x: list = [np.zeros(100, np.float32)]
    for _ in range(levels):
        x = [x] * fanout
    return x


def _self_referencing() -> list:
    loop: list = []
    loop.append(loop)
    return loop


def _deep(levels: int) -> list:
    x: list = []
    for _ in range(levels):
        x = [x]
    return x


_OBJ, _I8 = np.dtype("O"), np.dtype("i8")
# name -> (value stored under an entry of a sequence's dict, fragment of the refusal)
HOSTILE = {
    "object_field_over_int": (array((1,), dtype("V16", (3, "|", None, ("a", "b"), {"a": (_OBJ, 0), "b": (_I8, 0)},
                                                        16, 1, 63)), b"\x01" * 16), "refused dtype 'V16'"),
    "object_field_past_itemsize": (array((1,), dtype("i8", (3, "<", None, ("a",), {"a": (_OBJ, 64)}, 8, 8, 63)),
                                         b"\x01" * 8), "structured"),
    "object_dtype_with_fields": (array((1,), dtype("O8", (3, "|", None, ("a",), {"a": (_I8, 0)}, 8, 8, 63)),
                                       b"\x01" * 8), "structured"),
    "subarray_dtype": (array((1,), dtype("f8", (3, "<", (_I8, (4,)), None, None, 32, 8, 0)), b"\0" * 32),
                       "structured"),
    "bad_byte_order": (array((1,), dtype("f8", (3, "!", None, None, None, -1, -1, 0)), b"\0" * 8), "byte order"),
    "shape_past_payload": (array((10**6, 61), np.dtype("f4"), b"\0" * 16), "needs 244000000 bytes"),
    "payload_past_shape": (array((2,), np.dtype("f4"), b"\0" * 64), "needs 8 bytes"),
    "negative_shape": (array((-1, 3), np.dtype("f4"), b""), "shape"),
    "shape_not_ints": (array((2.5,), np.dtype("f4"), b"\0" * 8), "shape"),
    "too_many_dims": (array((1,) * 40, np.dtype("f4"), b"\0" * 4), "shape"),
    "old_state_layout_short": (array((4,), np.dtype("f8"), b"\0" * 8, version=0), "needs 32 bytes"),
    "state_not_a_tuple": (Crafted((_RECONSTRUCT, (np.ndarray, (0,), b"b"), {"shape": (1,)})), "array state"),
    "dtype_not_a_dtype": (array((1,), "f8", b"\0" * 8), "dtype is not"),
    "string_dtype": (array((1,), np.dtype("U4"), b"\0" * 16), "refused dtype 'U4'"),
    "complex_dtype": (array((1,), np.dtype("c16"), b"\0" * 16), "refused dtype 'c16'"),
    "datetime_dtype": (array((1,), np.dtype("M8[s]"), b"\0" * 8), "refused dtype"),
    "object_array_inside": (np.array([1, "x"], dtype=object), "object array inside"),
    "object_payload_short": (array((3,), _OBJ, [1]), "3 items declared"),
    "reconstruct_other_class": (Crafted((_RECONSTRUCT, (np.dtype, (0,), b"b"), None)), "reconstruct"),
    "dtype_without_init": (array((1,), NewDtype(), b"\0" * 8), "refused dtype ''"),
    "array_without_state": (Crafted((_RECONSTRUCT, (np.ndarray, (0,), b"b"))), "without its state"),
    "scalar_short_payload": (Crafted((_SCALAR, (np.dtype("f8"), b"\0\0"))), "needs 8 bytes"),
    "scalar_object_dtype": (Crafted((_SCALAR, (_OBJ, b"\0" * 8))), "scalar"),
    "expanding_lists": (_nested(8, 10), "expands to more than"),
    "self_referencing_list": (_self_referencing(), "contains itself"),
    "deep_nesting": (_deep(200), "nested more than"),
}
