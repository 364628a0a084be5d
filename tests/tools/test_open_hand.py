import numpy as np

from pipeline.hand.open_asset import build_open_asset, shipped_asset, write_shipped
from tools.open_hand import main


def test_the_shipped_asset_is_what_the_generator_writes_and_what_the_pipeline_loads(capsys):
    main(["--check"])  # exits 1 when the file is stale
    assert "is the generator's" in capsys.readouterr().out
    assert build_open_asset().checksum() == shipped_asset().checksum()


def test_an_asset_file_that_another_generator_wrote_is_not_used(open_hand, tmp_path):
    write_shipped(open_hand, tmp_path / "current.npz")
    assert shipped_asset(tmp_path / "current.npz").checksum() == open_hand.checksum()
    arrays = dict(np.load(tmp_path / "current.npz"))
    np.savez_compressed(tmp_path / "older.npz", **{**arrays, "generator": np.array("0" * 64)})
    assert shipped_asset(tmp_path / "older.npz") is None and shipped_asset(tmp_path / "missing.npz") is None
