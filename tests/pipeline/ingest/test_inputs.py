import os

import numpy as np
import pytest

from pipeline.ingest.inputs import InputLimits, file_problem, range_problem


def test_regular_files_inside_the_root_pass(tmp_path):
    (tmp_path / "a.npy").write_bytes(b"x" * 10)
    assert file_problem(tmp_path / "a.npy", tmp_path, InputLimits()) is None


def test_special_files_links_out_and_large_files_are_named_before_opening(tmp_path):
    root = tmp_path / "root"
    root.mkdir()
    os.mkfifo(root / "fifo.npy")
    (root / "zero.obj").symlink_to("/dev/zero")
    (tmp_path / "outside.npy").write_bytes(b"x")
    (root / "out.npy").symlink_to(tmp_path / "outside.npy")
    (root / "big.npy").write_bytes(b"x" * 3 * 2**20)
    limits = InputLimits(max_file_mb=2)
    assert "not a regular file" in file_problem(root / "fifo.npy", root, limits)
    assert "not a regular file" in file_problem(root / "zero.obj", root, limits)
    assert "out of the dataset root" in file_problem(root / "out.npy", root, limits)
    assert file_problem(root / "big.npy", root, limits) == "3 MB, over ingest.max_file_mb=2"
    assert "cannot be read" in file_problem(root / "missing.npy", root, limits)


def test_ranges_are_checked_after_the_float32_cast():
    assert range_problem(np.array([np.inf], np.float32), 100, "max_translation_m", "m") == \
        "holds NaN or infinite values (as float32)"
    assert range_problem(np.array([1e18], np.float32), 12.6, "max_angle_rad", "rad") == \
        "reaches 1e+18 rad, over ingest.max_angle_rad=12.6"
    assert range_problem(np.array([-3.0, 2.0], np.float32), 12.6, "max_angle_rad", "rad") is None


@pytest.mark.parametrize("values", [np.zeros((0, 3), np.float32)])
def test_empty_arrays_are_in_range(values):
    assert range_problem(values, 1.0, "max_translation_m", "m") is None
