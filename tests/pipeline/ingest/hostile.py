"""The hostile corpus: one input of every kind issue 19 names (unsafe and memory-unsafe pickles, files that expand,
special files and links, values past float32 or any physical range, duplicate and unsafe identities, material files
that point outside), written by the tests into one GraspXL root and one YCB root beside good objects, with the reject
row each must produce."""

from __future__ import annotations

import builtins
import importlib
import io
import os
import pickle
import shutil
import subprocess
import timeit
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.lib import format as npy_format

from pipeline.core.atomic import png_bytes
from tests.pipeline.core.hostile_pickles import HOSTILE, Crafted, array
from tests.pipeline.core.test_meshes import _textured_trimesh, _with_ihdr_size
from tests.pipeline.ingest.corpus import MTL, TRIANGLE, _raw_object, add_object, save_sequence, sequence_dict

GOOD_OBJECTS = ("good_a", "good_b", "mtl_with_options", "ply_list_first", "ply_comment_end_header")
GOOD_SEQUENCES = ("good_a/mano_dataset_1/1", "good_b/mano_dataset_1/1")
LIMITS = {"max_file_mb": 4, "max_frames": 200, "max_faces": 5000}  # ingest.<key> overrides the corpus runs with


@dataclass(frozen=True)
class Case:
    """One hostile input and the reject row it must produce."""

    name: str
    kind: str  # rejects.kind
    item: str  # rejects.item
    file: str  # the end of rejects.file
    reason: str  # a fragment of rejects.reason


def _code_execution(canary: Path) -> dict[str, tuple[tuple, int]]:
    """name -> (reduce tuple that would create canary if it ran, pickle protocol)."""
    target, inner = str(canary), pickle.dumps(Crafted((os.system, (f"touch {canary}",))))
    touch, write = (os.system, (f"touch {target}",)), f"open({target!r}, 'w')"
    return {
        "os_system_protocol_0": (touch, 0), "os_system_protocol_2": (touch, 2), "os_system_protocol_5": (touch, 5),
        "subprocess_call": ((subprocess.call, (["touch", target],)), 3),
        "builtins_exec": ((builtins.exec, (write,)), 3),
        "builtins_eval": ((builtins.eval, (write,)), 3),
        "builtins_open": ((builtins.open, (target, "w")), 3),
        "timeit_runs_a_string": ((timeit.timeit, (write,)), 3),
        "numpy_save": ((np.save, (target, np.zeros(1))), 3),
        "nested_pickle_loads": ((pickle.loads, (inner,)), 3),
        "import_module": ((importlib.import_module, ("antigravity",)), 3),
        "shutil_copyfile": ((shutil.copyfile, ("/etc/hostname", target)), 3),
    }


def _npy_with_protocol(path: Path, data, protocol: int) -> None:
    """A sequence .npy whose object array is pickled with the given protocol."""
    buf, wrapped = io.BytesIO(), np.array(data, dtype=object)
    npy_format.write_array_header_1_0(buf, npy_format.header_data_from_array_1_0(wrapped))
    path.write_bytes(buf.getvalue() + pickle.dumps(wrapped, protocol=protocol))


class _Writer:
    """Writes the corpus into root (GraspXL layout) and ycb (YCB layout), collecting the expected rejects."""

    def __init__(self, root: Path, ycb: Path, canary: Path) -> None:
        self.root, self.ycb, self.canary, self.cases, self.k = root, ycb, canary, [], 1

    def sequence(self, name: str, reason: str, data=None, kind: str = "sequence") -> Path:
        """good_a's next mano_<k>.npy (written from data when given) and its expected reject."""
        self.k += 1
        path = self.root / "mano_dataset_1" / "large" / "good_a" / f"mano_{self.k}.npy"
        if data is not None:
            save_sequence(self.root, "good_a", self.k, data)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.cases.append(Case(name, kind, f"good_a/mano_dataset_1/{self.k}", f"good_a/mano_{self.k}.npy", reason))
        return path

    def mesh(self, name: str, reason: str, file: str | None = None) -> Path:
        """object_dataset/large/<name>/ and its expected reject."""
        folder = self.root / "object_dataset" / "large" / name
        folder.mkdir(parents=True, exist_ok=True)
        self.cases.append(Case(name, "object", name, file or f"large/{name}/{name}.obj", reason))
        return folder

    def write(self) -> list[Case]:
        for step in (self._pickles, self._code, self._sequence_shapes, self._sequence_files,
                     self._meshes, self._textures, self._identities, self._ycb):
            step()
        return self.cases

    def _good(self) -> None:
        add_object(self.root, "good_a")
        add_object(self.root, "good_b", "cylinder_001")
        save_sequence(self.root, "good_a", 1, sequence_dict("good_a"))
        save_sequence(self.root, "good_b", 1, sequence_dict("good_b", seed=1))
        folder = add_object(self.root, "mtl_with_options").parent
        (folder / "mtl_with_options.mtl").write_text("newmtl material0\nKd 1 1 1\n"
                                                     "map_Kd -s 1 1 1 mtl_with_options.png\n")
        sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.04)
        for name, header_extra in (("ply_list_first", None), ("ply_comment_end_header", "comment end_header here")):
            path = self.root / "object_dataset" / "large" / name / f"{name}.ply"
            path.parent.mkdir(parents=True)
            path.write_text(_ascii_ply(sphere, list_first=header_extra is None, comment=header_extra))

    def _pickles(self) -> None:
        for name in sorted(HOSTILE):
            data = sequence_dict("good_a")
            data["right_hand"]["trans"] = HOSTILE[name][0]
            self.sequence(f"pickle_{name}", HOSTILE[name][1], data)

    def _code(self) -> None:
        for name, (reduced, protocol) in _code_execution(self.canary).items():
            data = sequence_dict("good_a")
            data["right_hand"]["trans"] = Crafted(reduced)
            refused = f"{reduced[0].__module__}.{reduced[0].__qualname__}"
            _npy_with_protocol(self.sequence(name, f"unsafe pickle: refused to load '{refused}'"), data, protocol)

    def _sequence_shapes(self) -> None:
        nan, short, mismatch, spun, far = (sequence_dict("good_a") for _ in range(5))
        nan["right_hand"]["pose"][3, 7] = np.nan
        short["right_hand"]["pose"] = short["right_hand"]["pose"][:, :44]
        mismatch["good_a"]["trans"] = mismatch["good_a"]["trans"][:-3]
        spun["right_hand"]["pose"][5, 3] = 1e18
        far["right_hand"]["trans"] = far["right_hand"]["trans"].astype(np.float64) + 1e39
        good = sequence_dict("good_a")
        cube = sequence_dict("good_a")
        cube["right_hand"]["rot"] = cube["right_hand"]["rot"][:, :, None]
        one_frame = {"right_hand": {k: v[:1] for k, v in good["right_hand"].items()},
                     "good_a": {k: v[:1] for k, v in good["good_a"].items()}}
        frames = sequence_dict("good_a")
        frames["right_hand"]["trans"] = [[0.0, 0.0, 0.0]] * 10**6
        declared = sequence_dict("good_a")
        declared["right_hand"]["pose"] = array((10**7, 45), np.dtype("f4"), b"")
        for name, reason, data in (
                ("nan_pose", "'right_hand.pose' holds NaN or infinite values (as float32)", nan),
                ("pose_44_wide", "'right_hand.pose' has shape (30, 44)", short),
                ("frame_counts_disagree", "disagree on the frame count", mismatch),
                ("pose_1e18_rad", "'right_hand.pose' reaches 1e+18 rad, over ingest.max_angle_rad=12.6", spun),
                ("trans_past_float32", "'right_hand.trans' holds NaN or infinite values (as float32)", far),
                ("rotations_3d", "'right_hand.rot' has shape (30, 3, 1)", cube),
                ("one_frame", "fewer than 2 frames", one_frame),
                ("missing_object_key", "missing object key 'good_a'",
                 {"right_hand": good["right_hand"], "other": good["good_a"]}),
                ("missing_hand_key", "missing hand key 'right_hand'", {"good_a": good["good_a"]}),
                ("hand_not_a_dict", "missing hand key 'right_hand'", {"right_hand": [1, 2], "good_a": good["good_a"]}),
                ("missing_pose", "missing key 'right_hand.pose'",
                 {"right_hand": {"rot": good["right_hand"]["rot"], "trans": good["right_hand"]["trans"]},
                  "good_a": good["good_a"]}),
                ("array_of_dicts", "expected a dict of arrays, found ndarray", [good]),
                ("million_frames", "holds 1000000 frames, over ingest.max_frames=200", frames),
                ("declared_not_present", "needs 1800000000 bytes", declared),
                ("300_frames", "holds 300 frames, over ingest.max_frames=200",
                 sequence_dict("good_a", frames=300, lift_at=20))):
            self.sequence(name, reason, data)
        self.sequence("never_rises", "object never rises 5.0 mm", sequence_dict("good_a", lift_at=None), "grasp")

    def _sequence_files(self) -> None:
        good = (self.root / "mano_dataset_1" / "large" / "good_a" / "mano_1.npy").read_bytes()
        self.sequence("truncated", "unreadable .npy").write_bytes(good[:300])
        self.sequence("empty_file", "unreadable .npy").write_bytes(b"")
        self.sequence("text_file", "unreadable .npy").write_text("right_hand: [1, 2, 3]\n")
        np.save(self.sequence("plain_array", "expected a dict of arrays, found ndarray"), np.zeros((5, 3)))
        header = io.BytesIO()
        npy_format.write_array_header_1_0(header, {"descr": "<f4", "fortran_order": False, "shape": (10**8, 45)})
        self.sequence("plain_array_declared_huge", "unreadable .npy").write_bytes(header.getvalue() + b"\0" * 64)
        os.mkfifo(self.sequence("fifo", "not a regular file"))
        (self.root.parent / "outside.npy").write_bytes(good)
        self.sequence("link_out_of_root", "leads out of the dataset root").symlink_to(self.root.parent / "outside.npy")
        self.sequence("device", "not a regular file").symlink_to("/dev/zero")
        self.sequence("folder_named_npy", "not a regular file").mkdir()
        with open(self.sequence("over_max_file_mb", "8 MB, over ingest.max_file_mb=4"), "wb") as fh:
            fh.truncate(8 * 2**20)
        folder = self.root / "mano_dataset_1" / "large" / "good_a"
        (folder / "mano_99999999999.npy").write_bytes(good)
        self.cases.append(Case("number_past_int32", "sequence", "good_a", "good_a/mano_99999999999.npy",
                               "over 2147483647"))
        (folder / "mano_01.npy").write_bytes(good)
        self.cases.append(Case("leading_zero_duplicate", "sequence", "good_a", "good_a/mano_01.npy",
                               "duplicate sequence: mano_dataset_1/large/good_a/mano_1.npy has the same number"))
        (folder / "mano_x.npy").write_bytes(good)
        self.cases.append(Case("not_mano_k", "sequence", "good_a", "good_a/mano_x.npy", "not mano_<k>.npy"))
        save_sequence(self.root, "ghost", 1, sequence_dict("ghost"))
        self.cases.append(Case("sequence_without_object", "sequence", "ghost/mano_dataset_1/1", "ghost/mano_1.npy",
                               "no ingested object"))
        unsafe = self.root / "mano_dataset_1" / "large" / "..." / "mano_1.npy"
        unsafe.parent.mkdir(parents=True)
        unsafe.write_bytes(good)
        self.cases.append(Case("unsafe_folder_name", "sequence", "...", ".../mano_1.npy", "not a safe name"))

    def _meshes(self) -> None:
        (self.mesh("garbage_obj", "no faces") / "garbage_obj.obj").write_text("\x00\x01 not a mesh \xff" * 20)
        (self.mesh("garbage_glb", "unreadable mesh", "garbage_glb.glb") / "garbage_glb.glb").write_bytes(
            b"glTF\x02\x00\x00\x00" + bytes(range(256)))
        (self.mesh("vertices_only", "no faces") / "vertices_only.obj").write_text("v 0 0 0\nv 1 0 0\n")
        (self.mesh("nan_vertex", "NaN") / "nan_vertex.obj").write_text(TRIANGLE.replace("v 0.1 0 0", "v nan 0 0"))
        (self.mesh("km_object", "its extent reaches 1e+06 m, over ingest.max_extent_m=5") / "km_object.obj"
         ).write_text(TRIANGLE.replace("0.1", "1000000"))
        (self.mesh("vertex_past_float32", "its extent holds NaN or infinite values (as float32)")
         / "vertex_past_float32.obj").write_text(TRIANGLE.replace("0.1", "1e39"))
        many = trimesh.creation.icosphere(subdivisions=4, radius=0.04)
        many.export(self.mesh("over_max_faces", "5120 faces, over ingest.max_faces=5000") / "over_max_faces.obj")
        with open(self.mesh("sparse_200_mb", "200 MB, over ingest.max_file_mb=4") / "sparse_200_mb.obj", "wb") as fh:
            fh.truncate(200 * 2**20)
        (self.mesh("dev_zero", "not a regular file") / "dev_zero.obj").symlink_to("/dev/zero")
        os.mkfifo(self.mesh("fifo_mesh", "not a regular file") / "fifo_mesh.obj")
        (self.root.parent / "outside.obj").write_text(TRIANGLE)
        (self.mesh("mesh_link_out", "leads out of the dataset root") / "mesh_link_out.obj"
         ).symlink_to(self.root.parent / "outside.obj")
        self.mesh("no_mesh_file", "folder holds no mesh file", "large/no_mesh_file")

    def _textures(self) -> None:
        black = png_bytes(np.zeros((4, 4, 3), np.uint8))
        for name, mtl, png in (
                ("missing_texture", MTL.format("missing_texture"), None),
                ("undecodable_texture", MTL.format("undecodable_texture"), b"PNG?no"),
                ("texture_without_uv", MTL.format("texture_without_uv"), black),
                ("mtllib_absolute", None, None),
                ("map_kd_outside", "newmtl m\nKd 1 1 1\nmap_Kd ../../../outside.png\n", None),
                ("map_kd_absolute", "newmtl m\nKd 1 1 1\nmap_Kd /etc/hostname\n", None)):
            reason = {"missing_texture": "missing", "undecodable_texture": "cannot be decoded",
                      "texture_without_uv": "no UV"}.get(name, "lies outside the object's folder")
            self.mesh(name, reason)
            mtllib = "/etc/passwd" if name == "mtllib_absolute" else f"{name}.mtl"
            _raw_object(self.root, name, f"mtllib {mtllib}\n" + TRIANGLE, mtl, png)
        (self.root.parent / "outside.png").write_bytes(black)
        bomb = self.mesh("glb_texture_12000px", "over the pixel limit", "glb_texture_12000px.glb")
        _textured_trimesh().export(bomb / "glb_texture_12000px.glb")
        path = bomb / "glb_texture_12000px.glb"
        path.write_bytes(_with_ihdr_size(path.read_bytes(), 12000, 12000))
        folder = self.mesh("mtl_texture_12000px", "over the pixel limit")
        add_object(self.root, "mtl_texture_12000px")
        png = folder / "mtl_texture_12000px.png"
        png.write_bytes(_with_ihdr_size(png.read_bytes(), 12000, 12000))

    def _identities(self) -> None:
        self.cases.append(Case("unsafe_object_id", "object", "bad id!", "large/bad id!", "safe name"))
        add_object(self.root, "bad id!")
        self.cases.append(Case("two_size_classes", "object", "good_b", "small/good_b",
                               "duplicate id: also under object_dataset/large"))
        (self.root / "object_dataset" / "small" / "good_b").mkdir(parents=True)
        (self.root / "object_dataset" / "small" / "good_b" / "good_b.obj").write_text(TRIANGLE)
        save_sequence(self.root, "garbage_obj", 1, sequence_dict("garbage_obj"))
        self.cases.append(Case("sequence_of_rejected_object", "sequence", "garbage_obj/mano_dataset_1/1",
                               "garbage_obj/mano_1.npy", "no ingested object"))

    def _ycb(self) -> None:
        for name in ("good_a", "unsafe name!", "empty_scan"):
            (self.ycb / name / "google_16k").mkdir(parents=True)
        (self.ycb / "good_a" / "google_16k" / "textured.obj").write_text(TRIANGLE)
        (self.ycb / "unsafe name!" / "google_16k" / "textured.obj").write_text(TRIANGLE)
        self.cases += [
            Case("ycb_id_taken", "object", "good_a", "good_a/google_16k/textured.obj", "duplicate object id"),
            Case("ycb_unsafe_id", "object", "unsafe name!", "unsafe name!", "not a safe name"),
            Case("ycb_no_mesh", "object", "empty_scan", "empty_scan", "no textured.obj")]


def _ascii_ply(mesh: trimesh.Trimesh, list_first: bool, comment: str | None) -> str:
    """An ASCII PLY of mesh whose header has a list element before the vertices, or a comment holding end_header."""
    vertices = f"element vertex {len(mesh.vertices)}\nproperty float x\nproperty float y\nproperty float z\n"
    faces = f"element face {len(mesh.faces)}\nproperty list uchar int vertex_indices\n"
    header = "ply\nformat ascii 1.0\n" + (f"{comment}\n" if comment else "")
    v_text = "".join(f"{x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in mesh.vertices)
    f_text = "".join(f"3 {a} {b} {c}\n" for a, b, c in mesh.faces)
    if list_first:
        return header + faces + vertices + "end_header\n" + f_text + v_text
    return header + vertices + faces + "end_header\n" + v_text + f_text


def write_good_inputs(root: Path, ycb: Path) -> None:
    """The good objects and sequences the corpus sits beside (root: GraspXL layout; ycb: an empty YCB root)."""
    _Writer(Path(root), Path(ycb), Path(root))._good()
    Path(ycb).mkdir(parents=True, exist_ok=True)


def write_hostile_corpus(root: Path, ycb: Path, canary: Path) -> list[Case]:
    """Write the corpus beside write_good_inputs' files; returns each case's expected reject."""
    return _Writer(Path(root), Path(ycb), Path(canary)).write()
