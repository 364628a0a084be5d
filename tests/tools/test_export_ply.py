import numpy as np
import pytest

from pipeline.handsplat.model import bind_to_faces, from_splats, to_splats
from pipeline.splat.ply import read_ply, write_ply
from tools.export_ply import main, pad_sh


def test_the_hand_ply_padded_to_degree_3_keeps_its_colours_and_its_binding(open_hand, tmp_path, capsys):
    model = bind_to_faces(open_hand, per_face=1, sh_degree=1)
    write_ply(to_splats(model, open_hand), tmp_path / "hand.ply")
    main([str(tmp_path / "hand.ply"), str(tmp_path / "hand_sh3.ply")])
    before, after = read_ply(tmp_path / "hand.ply"), read_ply(tmp_path / "hand_sh3.ply")
    assert after.degree == 3 and "SH degree 1 -> 3" in capsys.readouterr().out
    assert np.array_equal(after.sh[:, :4], before.sh) and not after.sh[:, 4:].any()
    assert np.array_equal(after.means, before.means) and after.extras.keys() == before.extras.keys()
    assert from_splats(after, open_hand).shN.shape[1] == 15


def test_padding_below_the_splats_degree_is_refused(open_hand):
    splats = to_splats(bind_to_faces(open_hand, per_face=1, sh_degree=2), open_hand)
    with pytest.raises(ValueError, match="the splats have SH degree 2, above 1"):
        pad_sh(splats, 1)
