import pyarrow as pa

from pipeline.sim.collision import DecompositionSettings
from pipeline.steps.collision import decompose_objects


def test_a_broken_mesh_is_rejected_and_the_others_decomposed(tmp_path):
    (tmp_path / "broken.obj").write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "box.obj").write_text("".join(f"v {x} {y} {z}\n" for x in (0, .1) for y in (0, .1) for z in (0, .1))
                                      + "f 1 2 4\nf 1 4 3\nf 5 7 8\nf 5 8 6\nf 1 5 6\nf 1 6 2\n"
                                      + "f 3 4 8\nf 3 8 7\nf 1 3 7\nf 1 7 5\nf 2 6 8\nf 2 8 4\n")
    rows = [{"object_id": name, "mesh_path": f"{name}.obj", "scale_to_m": 1.0, "center_offset": [0.0, 0.0, 0.0]}
            for name in ("box", "broken")]
    collision, rejects = decompose_objects(pa.Table.from_pylist(rows), DecompositionSettings(), tmp_path / "out",
                                           tmp_path)
    assert collision.column("object_id").to_pylist() == ["box"] and collision.column("method")[0].as_py() == "hull"
    assert rejects.column("item").to_pylist() == ["broken"]
    assert "cannot decompose" in rejects.column("reason")[0].as_py()
    assert (tmp_path / "out" / "box" / "part_00.obj").is_file()


def test_the_stage_s_folder_may_hold_its_tables_and_part_folders_only(tmp_path):
    from pipeline.steps.collision import own_names

    (tmp_path / "old_object").mkdir()
    (tmp_path / "old_object" / "part_00.obj").write_text("v 0 0 0\n")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("mine")
    names = own_names(tmp_path, ["box_000"])
    assert names == {"collision.parquet", "rejects.parquet", "box_000", "old_object"}  # not notes/
    assert own_names(tmp_path / "absent", []) == {"collision.parquet", "rejects.parquet"}
