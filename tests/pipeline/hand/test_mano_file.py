import os
import pickle
import re
import subprocess
import sys

import numpy as np
import pytest
import torch

from pipeline.hand import HandLayer, load_hand
from pipeline.hand.asset import HandAssetError
from tests.conftest import ROOT
from tests.pipeline.core.hostile_pickles import HOSTILE
from tests.pipeline.hand.mano_like_pickle import SparseState, mano_like_dict, write_mano_like_pickle


@pytest.fixture
def mano_pkl(tmp_path, open_hand):
    return write_mano_like_pickle(mano_like_dict(open_hand), tmp_path / "MANO_RIGHT.pkl")


@pytest.mark.parametrize("protocol", [0, 2])
def test_official_structure_loads_without_chumpy_or_scipy_classes(tmp_path, open_hand, protocol):
    path = write_mano_like_pickle(mano_like_dict(open_hand), tmp_path / "MANO_RIGHT.pkl", protocol)
    raw = path.read_bytes()
    assert b"chumpy.ch" in raw and b"csc_matrix" in raw
    assert (b"copy_reg" in raw) == (protocol == 0)
    asset = load_hand(path)
    for key, value in open_hand.arrays().items():
        np.testing.assert_allclose(getattr(asset, key), value, err_msg=key)
    assert asset.name == "mano:MANO_RIGHT.pkl"


def test_same_layer_code_poses_both(mano_pkl, open_hand):
    torch.manual_seed(0)
    rot, pose, betas = torch.randn(3, 3) * 0.5, torch.randn(3, 45) * 0.3, torch.randn(3, 10)
    a = HandLayer(open_hand)(rot, pose, betas)
    b = HandLayer(load_hand(mano_pkl))(rot, pose, betas)
    torch.testing.assert_close(a.vertices, b.vertices)
    torch.testing.assert_close(a.joints21, b.joints21)


def test_foreign_class_is_refused(tmp_path, open_hand):
    data = mano_like_dict(open_hand)
    data["trap"] = _Exploit()
    path = write_mano_like_pickle(data, tmp_path / "evil.pkl")
    with pytest.raises(HandAssetError, match=rf"^{re.escape(str(path))}: unsafe pickle: .*(posix|os)\.system"):
        load_hand(path)


class _Exploit:
    def __reduce__(self):
        return (os.system, ("echo pwned",))


def test_missing_array_is_named(tmp_path, open_hand):
    data = mano_like_dict(open_hand)
    del data["weights"]
    with pytest.raises(HandAssetError, match="weights"):
        load_hand(write_mano_like_pickle(data, tmp_path / "partial.pkl"))


def test_wrong_shape_is_named(tmp_path, open_hand):
    data = mano_like_dict(open_hand)
    data["v_template"] = data["v_template"][:700]
    with pytest.raises(HandAssetError, match="v_template"):
        load_hand(write_mano_like_pickle(data, tmp_path / "short.pkl"))


def test_npz_cache_is_written_beside_the_file_and_reused(mano_pkl):
    first = load_hand(mano_pkl, cache=True)
    cached = list(mano_pkl.parent.glob("MANO_RIGHT.*.grasplat.npz"))
    assert len(cached) == 1
    with np.load(cached[0], allow_pickle=False) as data:
        assert "v_template" in data
    assert load_hand(mano_pkl, cache=True).checksum() == first.checksum()


def test_plain_pickle_of_a_non_dict_is_rejected(tmp_path):
    path = tmp_path / "list.pkl"
    path.write_bytes(pickle.dumps([1, 2, 3], protocol=2))
    with pytest.raises(HandAssetError, match="dict"):
        load_hand(path)


@pytest.mark.parametrize("name", ["object_payload_short", "object_field_over_int", "shape_past_payload"])
def test_memory_unsafe_arrays_in_a_mano_file_are_refused_naming_it(tmp_path, open_hand, name):
    data = mano_like_dict(open_hand)
    data["weights"] = HOSTILE[name][0]
    path = write_mano_like_pickle(data, tmp_path / "MANO_RIGHT.pkl")
    expected = rf"^{re.escape(str(path))}: unsafe pickle: .*{re.escape(HOSTILE[name][1])}"
    with pytest.raises(HandAssetError, match=expected):
        load_hand(path)


def test_no_memory_unsafe_mano_file_ends_the_process_with_a_signal(tmp_path, open_hand):
    for name, (value, _) in HOSTILE.items():
        data = mano_like_dict(open_hand)
        data["weights"] = value
        write_mano_like_pickle(data, tmp_path / f"{name}.pkl")
    script = ("import sys, pathlib\nfrom pipeline.hand import load_hand\n"
              "from pipeline.hand.asset import HandAssetError\n"
              "for p in sorted(pathlib.Path(sys.argv[1]).glob('*.pkl')):\n"
              "    try:\n        load_hand(p)\n        print('LOADED', p.name)\n"
              "    except HandAssetError as exc:\n        assert str(p) in str(exc), exc\n")
    run = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0, run.stderr[-2000:]  # a signal would be a negative return code
    assert "LOADED" not in run.stdout


@pytest.mark.parametrize("content", [b"", b"hello, this is text\n", "truncated"])
def test_empty_text_and_truncated_mano_files_are_named_in_one_line(tmp_path, mano_pkl, content):
    path = tmp_path / "broken.pkl"
    path.write_bytes(mano_pkl.read_bytes()[:5000] if content == "truncated" else content)
    with pytest.raises(HandAssetError, match=rf"^{re.escape(str(path))}: not a readable pickle") as err:
        load_hand(path)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("change, fragment", [
    (lambda st: st["indices"].__setitem__(0, -1), "indices or indptr"),
    (lambda st: st["indices"].__setitem__(0, 16), "indices or indptr"),
    (lambda st: st.__setitem__("_shape", (10**6, 10**6)), "declares shape"),
    (lambda st: st.__setitem__("indptr", st["indptr"][:-1]), "indices or indptr"),
])
def test_sparse_regressor_indices_and_shape_are_checked(tmp_path, open_hand, change, fragment):
    data = mano_like_dict(open_hand)
    matrix = data["J_regressor"]
    state = {"data": matrix.data, "indices": matrix.indices.copy(), "indptr": matrix.indptr, "_shape": matrix.shape}
    change(state)
    data["J_regressor"] = SparseState(state)
    with pytest.raises(HandAssetError, match=f"J_regressor.*{fragment}"):
        load_hand(write_mano_like_pickle(data, tmp_path / "MANO_RIGHT.pkl"))
