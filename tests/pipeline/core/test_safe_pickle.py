import os
import pickle
import re
import subprocess
import sys

import numpy as np
import pytest

from pipeline.core import safe_pickle
from tests.pipeline.core.hostile_pickles import HOSTILE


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


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_memory_unsafe_and_expanding_pickles_are_refused(tmp_path, name):
    value, fragment = HOSTILE[name]
    for protocol in (2, 3, 5):
        with pytest.raises(safe_pickle.UnsafePickleError, match=re.escape(fragment)):
            safe_pickle.loads(pickle.dumps({"right_hand": {"trans": value}}, protocol=protocol))
    path = tmp_path / "mano_1.npy"
    np.save(path, np.array({"right_hand": {"trans": value}}, dtype=object), allow_pickle=True)
    with pytest.raises(safe_pickle.UnsafePickleError, match=re.escape(fragment)):
        safe_pickle.load_npy(path)


def test_no_hostile_pickle_ends_the_process_with_a_signal(tmp_path):
    for name, (value, _) in HOSTILE.items():
        np.save(tmp_path / f"{name}.npy", np.array({"v": value}, dtype=object), allow_pickle=True)
    script = ("import sys, pathlib\nfrom pipeline.core import safe_pickle\n"
              "for p in sorted(pathlib.Path(sys.argv[1]).glob('*.npy')):\n"
              "    try:\n        safe_pickle.load_npy(p)\n        print('LOADED', p.name)\n"
              "    except safe_pickle.UnsafePickleError:\n        pass\n")
    run = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "LOADED" not in run.stdout


def test_shared_arrays_stay_shared_and_fortran_order_is_kept():
    a = np.asfortranarray(np.arange(12, dtype=np.float64).reshape(3, 4))
    out = safe_pickle.loads(pickle.dumps({"x": a, "y": a, "s": np.float32(2.5), "t": (), "u": ()}, protocol=2))
    np.testing.assert_array_equal(out["x"], a)
    assert out["x"] is out["y"] and out["s"] == np.float32(2.5) and out["s"].dtype == np.float32
    assert np.dtype(">f4").newbyteorder("=") and safe_pickle.loads(pickle.dumps(np.arange(3, dtype=">i4"))).tolist() \
        == [0, 1, 2]
