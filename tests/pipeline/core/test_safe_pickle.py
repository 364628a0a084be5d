import os
import pickle

import numpy as np
import pytest

from pipeline.core import safe_pickle


class _Exploit:
    def __reduce__(self):
        return (os.system, ("echo pwned",))


def _npy_with_object(path, obj) -> None:
    np.save(path, np.array(obj, dtype=object), allow_pickle=True)


def test_dict_of_arrays_round_trips(tmp_path):
    data = {"right_hand": {"trans": np.arange(6, dtype=np.float32).reshape(2, 3)}, "k": [1, 2.5, "x"]}
    for protocol in (2, 3, 5):
        out = safe_pickle.loads(pickle.dumps(data, protocol=protocol))
        np.testing.assert_array_equal(out["right_hand"]["trans"], data["right_hand"]["trans"])
        assert out["k"] == [1, 2.5, "x"]


def test_npy_object_array_is_unpickled_safely(tmp_path):
    path = tmp_path / "seq.npy"
    arr = {"a": np.ones((3, 45), np.float32)}
    np.save(path, np.array(arr, dtype=object), allow_pickle=True)
    out = safe_pickle.load_npy(path)
    np.testing.assert_array_equal(out["a"], arr["a"])


def test_plain_npy_loads_without_pickle(tmp_path):
    path = tmp_path / "plain.npy"
    np.save(path, np.arange(5.0))
    np.testing.assert_array_equal(safe_pickle.load_npy(path), np.arange(5.0))


@pytest.mark.parametrize("payload", [_Exploit(), {"ok": 1, "bad": _Exploit()}])
def test_code_execution_is_refused(tmp_path, payload):
    path = tmp_path / "evil.npy"
    path.write_bytes(b"")
    with pytest.raises(safe_pickle.UnsafePickleError, match="system"):
        safe_pickle.loads(pickle.dumps(payload))
    np.save(path, np.array({"x": payload}, dtype=object), allow_pickle=True)
    with pytest.raises(safe_pickle.UnsafePickleError):
        safe_pickle.load_npy(path)


def test_other_classes_are_refused():
    from collections import OrderedDict

    with pytest.raises(safe_pickle.UnsafePickleError, match="collections.OrderedDict"):
        safe_pickle.loads(pickle.dumps(OrderedDict(a=1)))
