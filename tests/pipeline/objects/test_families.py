import numpy as np
import pytest
import trimesh

from pipeline.objects.families import FAMILIES
from pipeline.objects.textures import PATTERNS, texture


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_family_is_closed_outward_and_graspable(family, seed):
    mesh = FAMILIES[family](np.random.default_rng(seed))
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    tm.merge_vertices(merge_tex=True, merge_norm=True)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    assert 0.05 <= tm.extents.max() <= 0.25
    assert mesh.uv.min() >= 0 and mesh.uv.max() <= 1 and len(mesh.uv) == len(mesh.vertices)


@pytest.mark.parametrize("pattern", PATTERNS)
def test_textures_are_seeded(pattern):
    a = texture(pattern, np.random.default_rng(3), 64)
    b = texture(pattern, np.random.default_rng(3), 64)
    assert a.shape == (64, 64, 3) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    assert len(np.unique(a.reshape(-1, 3), axis=0)) > 2


def test_unknown_pattern_is_named():
    with pytest.raises(ValueError, match="unknown texture pattern"):
        texture("plaid", np.random.default_rng(0))
