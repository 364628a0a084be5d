"""The grasps to try in simulation (the dataset's, and predictions moved into the object's frame) and the runner
that poses a hand model at a grasp, places a trial hand there beside the object and runs the trial."""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pyarrow as pa
import torch
import trimesh

from pipeline.core.rotations import axis_angle_to_matrix, matrix_to_axis_angle
from pipeline.grasp.surface import ObjectSurface
from pipeline.hand import HandLayer
from pipeline.hand.asset import HandAsset
from pipeline.hand.frames import to_object
from pipeline.sim.capsule_hand import palm_side
from pipeline.sim.collision import read_parts
from pipeline.sim.hands import BUILT_IN, HANDS, MANO_CAPSULE, PlacedHand
from pipeline.sim.robot_rig import RobotRig
from pipeline.sim.robots import RobotHand
from pipeline.sim.scene import Physics
from pipeline.sim.softhand import SoftHandSettings
from pipeline.sim.trial import Protocol, TrialResult, run_trial


@dataclass(frozen=True)
class GraspToTest:
    """A grasp in the object's frame (the grasps table's MANO convention) and where it came from."""

    variant: str
    method: str
    seed: int  # training seed of a model's prediction (-1 for the dataset's grasps)
    grasp_id: str
    object_id: str
    split: str
    hand_rot: np.ndarray  # [3] axis-angle
    hand_pose: np.ndarray  # [45] minus hands_mean
    betas: np.ndarray  # [10]
    hand_trans: np.ndarray  # [3] m


def ground_truth(grasps: pa.Table, splits: dict[str, str] | None = None) -> list[GraspToTest]:
    """Every grasp of the dataset, as the sanity ceiling; splits (grasp id -> split) relabels grasps, e.g. as the
    evaluation's test and zero-shot sets."""
    splits = splits or {}
    return [GraspToTest("ground_truth", "ground_truth", -1, g["sequence_id"], g["object_id"],
                        splits.get(g["sequence_id"], g["split"]),
                        *(np.asarray(g[k], np.float64) for k in ("hand_rot", "hand_pose", "betas", "hand_trans")))
            for g in grasps.to_pylist()]


def from_predictions(predictions: pa.Table, grasps: pa.Table, views: pa.Table, methods: tuple[str, ...],
                     first_seed_only: bool = False) -> list[GraspToTest]:
    """Predictions of methods (camera frame; of every seed, or of the lowest only) moved into the object's frame
    through each grasp's input camera."""
    by_id = {g["sequence_id"]: g for g in grasps.to_pylist()}
    cams = {r["grasp_id"]: r["camera_to_world"] for r in views.to_pylist() if r["kind"] == "input"}
    rows = [r for r in predictions.to_pylist() if r["method"] in methods and r["grasp_id"] in cams]
    if not rows:
        return []
    if first_seed_only:
        first = min(r["seed"] for r in rows)
        rows = [r for r in rows if r["seed"] == first]
    f = lambda key, src: torch.as_tensor(np.asarray([s[key] for s in src], np.float64))  # noqa: E731
    gts = [by_id[r["grasp_id"]] for r in rows]
    offset = f("wrist", gts) - f("hand_trans", gts)
    c2o = torch.as_tensor(np.asarray([cams[r["grasp_id"]] for r in rows], np.float64)).reshape(-1, 4, 4)
    rot, trans = to_object(axis_angle_to_matrix(f("pred_global_orient", rows)), f("pred_transl", rows), offset, c2o)
    rotvec = matrix_to_axis_angle(rot).numpy()
    return [GraspToTest(r["variant"], r["method"], r["seed"], r["grasp_id"], r["object_id"], r["split"], rotvec[k],
                        np.asarray(r["pred_hand_pose"], np.float64), np.asarray(g["betas"], np.float64),
                        trans[k].numpy()) for k, (r, g) in enumerate(zip(rows, gts, strict=True))]


class MeshDepth:
    """How deep points go inside an object mesh (the grasp optimiser's open3d surface queries, which take the
    majority of several rays as inside on a mesh with holes)."""

    def __init__(self, mesh: trimesh.Trimesh) -> None:
        self.surface = ObjectSurface(mesh.vertices, mesh.faces)

    def __call__(self, points: np.ndarray) -> float:  # [V, 3] -> m
        return float(max(0.0, -self.surface.query(np.asarray(points, np.float64))[0].min()))


class TrialRunner:
    """Poses hands with one hand layer and runs the trials of grasps on one object at a time, with any hand of
    pipeline.sim.hands."""

    def __init__(self, asset: HandAsset, physics: Physics, protocol: Protocol,
                 softhand: SoftHandSettings = SoftHandSettings(), menagerie_root: Path | None = None) -> None:
        self.layer = HandLayer(asset)
        self.softhand, self.menagerie_root = softhand, menagerie_root
        self.rigs: dict[str, RobotRig] = {}
        self.owner = asset.weights.argmax(1)
        self.physics, self.protocol = physics, protocol
        with torch.no_grad():
            curled = self.layer(torch.zeros(1, 3), torch.zeros(1, 45)).joints21[0].double().numpy()
        self.side = palm_side(curled)  # the grasps table's zero pose is MANO's mean (curled) hand

    def posed(self, g: GraspToTest) -> tuple[np.ndarray, np.ndarray]:
        """Joints [21, 3] and vertices [778, 3] of the grasp's hand, object frame."""
        t = lambda a: torch.as_tensor(np.asarray(a, np.float32))[None]  # noqa: E731
        with torch.no_grad():
            out = self.layer(t(g.hand_rot), t(g.hand_pose), t(g.betas), t(g.hand_trans))
        return out.joints21[0].double().numpy(), out.vertices[0].double().numpy()

    def rig(self, robot: RobotHand) -> RobotRig:
        """The Menagerie hand's rig, built at its first trial from menagerie_root."""
        if robot.name not in self.rigs:
            if self.menagerie_root is None:
                raise ValueError(f"the {robot.name} hand needs simulate.menagerie_root (a copy of mujoco_menagerie)")
            self.rigs[robot.name] = RobotRig(self.menagerie_root, robot, self.physics, self.protocol)
        return self.rigs[robot.name]

    def place(self, g: GraspToTest, parts: list, hand: str, depth_of: MeshDepth | None = None) -> PlacedHand:
        """hand (a name of pipeline.sim.hands.HANDS) placed at g beside the object made of parts; depth_of, when
        given, measures how deep a hand's mesh lies in the object."""
        return HANDS[hand].place(self, g, parts, depth_of)

    def trial(self, g: GraspToTest, parts: list, depth_of: MeshDepth, hand: str = MANO_CAPSULE.name) -> TrialResult:
        """The trial of g with hand; a non-finite grasp is a failed trial, not an error. A robot hand's result
        records its median fingertip retargeting residual."""
        values = np.concatenate([g.hand_rot, g.hand_pose, g.betas, g.hand_trans])
        if not np.isfinite(values).all():
            return TrialResult.invalid("nan_prediction")
        placed = self.place(g, parts, hand, depth_of)
        result = run_trial(placed.model, placed.control, self.protocol, placed.depth)
        result.retarget_residual_m = placed.residual_m
        return result


def load_parts(collision_row: dict, base: Path) -> list:
    """The collision parts of a collision-table row."""
    return read_parts([base / p for p in collision_row["part_paths"]])


def _add_visual(spec: mujoco.MjSpec, mesh: trimesh.Trimesh, folder: Path) -> dict[str, bytes]:
    """The object's textured mesh as a geom that only shows (no collisions), its files written to folder and
    returned by name."""
    text, extra = trimesh.exchange.obj.export_obj(mesh, include_texture=True, return_texture=True,
                                                  mtl_name="visual.mtl")
    files = {"visual.obj": text.encode(), **extra}
    for name, data in files.items():
        (folder / name).write_bytes(data)
    spec.add_mesh(name="visual", file="visual.obj")
    material = spec.add_material(name="visual")
    textures = [name for name in files if name.lower().endswith(".png")]
    if textures:
        spec.add_texture(name="visual", type=mujoco.mjtTexture.mjTEXTURE_2D, file=textures[0])
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "visual"
    spec.body("object").add_geom(name="visual", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="visual",
                                 material="visual", contype=0, conaffinity=0, group=1)
    return files


def scene_xml(runner: TrialRunner, g: GraspToTest, parts: list, hand: str, visual: trimesh.Trimesh,
              assets: str) -> tuple[str, dict[str, bytes]]:
    """The MJCF of g's trial scene with hand (at the grasp, before the trial opens the fingers) and the object's
    textured mesh, for `python -m mujoco.viewer --mjcf=FILE`; the files it needs, to be written to the folder
    assets beside it."""
    spec = runner.place(g, parts, hand).spec
    if spec is None:
        raise ValueError(f"the {hand} hand's scenes are not saved as MJCF (only {', '.join(BUILT_IN)})")
    with tempfile.TemporaryDirectory() as tmp:  # MuJoCo reads the files to compile the scene
        spec.meshdir = spec.texturedir = tmp
        files = _add_visual(spec, visual, Path(tmp))
        spec.compile()
        xml = spec.to_xml()
    return xml.replace(f'meshdir="{tmp}"', f'meshdir="{assets}"').replace(f'texturedir="{tmp}"',
                                                                         f'texturedir="{assets}"'), files
