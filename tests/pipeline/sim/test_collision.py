import numpy as np
import trimesh

from pipeline.sim.collision import DecompositionSettings, decompose, read_parts, volume_ratio, write_parts


def test_a_convex_object_is_its_hull_and_a_torus_is_split():
    box = decompose(trimesh.creation.box((0.1, 0.05, 0.08)), DecompositionSettings())
    assert box.method == "hull" and len(box.parts) == 1
    torus = trimesh.creation.torus(0.05, 0.015)
    parts = decompose(torus, DecompositionSettings())
    assert parts.method == "coacd" and len(parts.parts) >= 4
    assert 0.9 < volume_ratio(parts.parts, torus) < 1.4


def test_a_failed_decomposition_falls_back_to_the_hull(monkeypatch):
    import coacd

    def broken(*args, **kwargs):
        raise RuntimeError("no manifold")

    monkeypatch.setattr(coacd, "run_coacd", broken)
    out = decompose(trimesh.creation.torus(0.05, 0.015), DecompositionSettings())
    assert out.method == "hull_fallback" and "no manifold" in out.note and len(out.parts) == 1


def test_parts_round_trip(tmp_path):
    parts = decompose(trimesh.creation.torus(0.05, 0.015), DecompositionSettings()).parts
    back = read_parts(write_parts(tmp_path / "t", parts))
    assert len(back) == len(parts)
    for (v0, f0), (v1, f1) in zip(parts, back, strict=True):
        np.testing.assert_allclose(v1, v0, atol=1e-6)
        np.testing.assert_array_equal(f1, f0)


def test_a_cached_decomposition_is_reused_for_the_same_mesh_and_settings_only(tmp_path):
    import json

    mesh = trimesh.creation.annulus(0.02, 0.04, 0.03)  # concave: CoACD runs
    first = decompose(mesh, DecompositionSettings(), tmp_path)
    (folder,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    meta = json.loads((folder / "decomposition.json").read_text())
    (folder / "decomposition.json").write_text(json.dumps({**meta, "note": "read back"}))  # marks a cache hit
    again = decompose(mesh.copy(), DecompositionSettings(), tmp_path)
    assert again.note == "read back" and again.method == first.method == "coacd"
    assert len(again.parts) == len(first.parts) and np.abs(again.parts[0][0] - first.parts[0][0]).max() < 1e-6
    other = decompose(mesh, DecompositionSettings(threshold=0.1), tmp_path, store=False)
    assert other.note == "" and len([p for p in tmp_path.iterdir() if p.is_dir()]) == 1
