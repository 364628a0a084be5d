import hashlib

import pytest
import trimesh

from pipeline.ingest.graspxl import EMBEDDED_MARKER
from pipeline.objects.catalog import object_ids, write_catalog


def _digest(root) -> dict:
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_layout_is_graspxl_like_and_textured(tmp_path):
    paths = write_catalog(tmp_path, 6, seed=0, texture_size=32)
    assert [p.parent.name for p in paths] == object_ids(6)
    for p in paths:
        assert p == tmp_path / "object_dataset" / "large" / p.stem / f"{p.stem}.obj"
        mesh = trimesh.load(p, force="mesh")
        assert mesh.visual.kind == "texture" and mesh.visual.material.image.size == (32, 32)
        assert abs(mesh.bounds.mean(axis=0)).max() < 1e-6  # centred on the bounding box


def test_same_seed_gives_same_bytes(tmp_path):
    write_catalog(tmp_path / "a", 4, seed=1, texture_size=16)
    write_catalog(tmp_path / "b", 4, seed=1, texture_size=16)
    assert _digest(tmp_path / "a") == _digest(tmp_path / "b")
    write_catalog(tmp_path / "c", 4, seed=2, texture_size=16)
    assert _digest(tmp_path / "a") != _digest(tmp_path / "c")


def test_rewriting_replaces_its_own_catalog_only(tmp_path):
    write_catalog(tmp_path, 5, seed=0, texture_size=16)
    write_catalog(tmp_path, 2, seed=0, texture_size=16)
    assert len(list((tmp_path / "object_dataset" / "large").iterdir())) == 2
    foreign = tmp_path / "theirs"
    (foreign / "object_dataset").mkdir(parents=True)
    with pytest.raises(FileExistsError):
        write_catalog(foreign, 1, seed=0)
    assert (tmp_path / EMBEDDED_MARKER).is_file()


def test_families_are_taken_in_turn_and_an_unknown_one_is_named(tmp_path):
    assert object_ids(7) == ["box_000", "cylinder_001", "bottle_002", "mug_003", "sphere_004", "torus_005", "box_006"]
    paths = write_catalog(tmp_path, 4, seed=0, texture_size=16, families=("pot", "roundbox"))
    assert [p.stem for p in paths] == ["pot_000", "roundbox_001", "pot_002", "roundbox_003"]
    with pytest.raises(ValueError, match=r"unknown shape families \['plate'\]: choose from box, .*roundbox"):
        write_catalog(tmp_path / "x", 2, seed=0, families=("box", "plate"))
    assert not (tmp_path / "x").exists()
