from pipeline.ingest.ycb import find_ycb
from tests.pipeline.ingest.corpus import write_flat_mi_ycb, write_pybullet_ycb, write_ycb


def test_pybullet_layout_takes_the_visual_mesh_beside_the_collision_mesh(tmp_path):
    visual = write_pybullet_ycb(tmp_path / "ycb" / "YcbMustardBottle", "bottle_002", 1.0, 1.0)
    assert find_ycb(tmp_path / "ycb") == ([("YcbMustardBottle", visual)], [])
    assert find_ycb(visual.parent) == ([("YcbMustardBottle", visual)], [])  # the object's own folder as the root


def test_flat_layouts_with_any_texture_name(tmp_path):
    mesh = write_flat_mi_ycb(tmp_path / "ycb" / "006_mustard_bottle", "bottle_002", 100.0)
    made = write_ycb(tmp_path / "ycb", 1.0)
    entries, problems = find_ycb(tmp_path / "ycb")
    assert dict(entries) == {"006_mustard_bottle": mesh, **made} and problems == []


def test_the_textured_mesh_wins_among_several_and_a_tie_is_named(tmp_path):
    folder = tmp_path / "ycb" / "scan"
    write_flat_mi_ycb(folder, "box_000", 1.0)
    (folder / "textured.obj").rename(folder / "scan_a.obj")
    (folder / "scan_b.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")  # no material
    assert find_ycb(tmp_path / "ycb") == ([("scan", folder / "scan_a.obj")], [])
    (folder / "scan_c.obj").write_bytes((folder / "scan_a.obj").read_bytes())
    entries, problems = find_ycb(tmp_path / "ycb")
    assert entries == [] and problems == [("scan", folder, "2 mesh files and none preferred: scan_a.obj, scan_c.obj")]


def test_a_folder_with_only_a_collision_mesh_is_a_problem_not_silence(tmp_path):
    folder = write_pybullet_ycb(tmp_path / "only_hull", "box_000", 1.0, 1.0).parent
    for name in ("textured_simple_reoriented.obj", "textured_simple_reoriented.mtl"):
        (folder / name).unlink()
    entries, problems = find_ycb(folder)
    assert entries == [] and problems == [("only_hull", folder, "no textured.obj or mesh file found (collision "
                                                                "meshes are not used)")]


def test_a_mesh_linked_from_outside_the_folder_is_never_opened_to_pick_one(tmp_path):
    outside = write_flat_mi_ycb(tmp_path / "elsewhere", "box_000", 1.0)  # textured, but out of the YCB root
    folder = tmp_path / "ycb" / "scan"
    folder.mkdir(parents=True)
    (folder / "scan_a.obj").symlink_to(outside)
    (folder / "scan_b.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    entries, problems = find_ycb(tmp_path / "ycb")  # read, the link's textured material would have picked it
    assert entries == [] and problems == [("scan", folder, "2 mesh files and none preferred: scan_a.obj, scan_b.obj")]
