"""The grasps to try in simulation (the dataset's, and predictions moved into the object's frame) and the runner
that poses a hand model at a grasp, builds its MuJoCo scene with the object and runs the trial."""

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
from pipeline.sim.capsule_hand import capsule_hand, palm_side
from pipeline.sim.collision import read_parts
from pipeline.sim.robot_rig import RobotRig
from pipeline.sim.robots import ROBOTS
from pipeline.sim.scene import Physics, add_capsule_hand, add_object, capsule_control, new_spec
from pipeline.sim.softhand import SoftHandSettings, add_softhand, softhand_control, softhand_pose
from pipeline.sim.trial import (
    HandControl,
    Protocol,
    TrialResult,
    deepest_contact,
    geom_owners,
    run_trial,
    withdrawn,
)

BUILT_IN_HANDS = ("mano_capsule", "softhand")  # hands that need no model files
HANDS = (*BUILT_IN_HANDS, *ROBOTS)  # and Menagerie's, read from a menagerie root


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
    """Poses hands with one hand layer and runs the trials of grasps on one object at a time."""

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

    def capsule_scene(self, g: GraspToTest, parts: list, posed: tuple | None = None) -> mujoco.MjSpec:
        """The MANO-capsule hand at g (posed: self.posed(g) when already computed) with the object."""
        joints, verts = posed if posed is not None else self.posed(g)
        bones, hinges = capsule_hand(joints, verts, self.owner, self.side)
        spec = new_spec(self.physics)
        add_capsule_hand(spec, bones, hinges, self.physics)
        add_object(spec, parts, self.physics)
        return spec

    def softhand_scene(self, position: np.ndarray, rotation: np.ndarray, parts: list,
                       withdraw: float = 0.0) -> mujoco.MjSpec:
        """The SoftHand at its palm frame (position [3], rotation [3, 3]), moved withdraw metres back along its
        palm's normal, with the object."""
        spec = new_spec(self.physics)
        add_softhand(spec, position - withdraw * rotation[:, 1], rotation, self.physics, self.softhand)
        add_object(spec, parts, self.physics)
        return spec

    def softhand_placed(self, g: GraspToTest, parts: list) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
        """The SoftHand's scene, withdrawn along its palm's normal (5 mm steps, up to softhand.max_withdraw) until
        the open hand is no deeper in the object than the protocol allows: it is larger than MANO's hand and its
        straight open fingers can cut through an object that MANO's curled ones wrap around."""
        position, rotation = softhand_pose(self.posed(g)[0], self.side, self.softhand.tilt_deg)

        def place(back: float) -> tuple[mujoco.MjSpec, mujoco.MjModel, mujoco.MjData]:
            spec = self.softhand_scene(position, rotation, parts, back)
            model = spec.compile()
            data = mujoco.MjData(model)
            mujoco.mj_forward(model, data)
            return spec, model, data

        spec, model, _ = withdrawn(place, lambda p: deepest_contact(p[1], p[2], geom_owners(p[1])),
                                   self.protocol.max_penetration_m, self.softhand.max_withdraw)
        return spec, model

    def robot_placed(self, g: GraspToTest, parts: list, hand: str) -> tuple[mujoco.MjModel, HandControl, np.ndarray]:
        """The scene of g with a Menagerie hand retargeted to it, its control and fingertip residuals [F] (m)."""
        if hand not in self.rigs:
            if self.menagerie_root is None:
                raise ValueError(f"the {hand} hand needs simulate.menagerie_root (a copy of mujoco_menagerie)")
            self.rigs[hand] = RobotRig(self.menagerie_root, ROBOTS[hand], self.physics, self.protocol)
        joints21 = self.posed(g)[0]
        position, frame = softhand_pose(joints21, self.side, 0.0)
        return self.rigs[hand].placed(joints21, position, frame, parts)

    def trial(self, g: GraspToTest, parts: list, depth_of: MeshDepth, hand: str = "mano_capsule") -> TrialResult:
        """The trial of g with hand (one of HANDS); a non-finite grasp is a failed trial, not an error.

        The MANO-capsule hand's penetration is its mesh's depth in the object; the other hands', their geoms'.
        A robot hand's result records its median fingertip retargeting residual."""
        values = np.concatenate([g.hand_rot, g.hand_pose, g.betas, g.hand_trans])
        if not np.isfinite(values).all():
            return TrialResult.invalid("nan_prediction")
        if hand in ROBOTS:
            model, control, residual = self.robot_placed(g, parts, hand)
            result = run_trial(model, control, self.protocol)
            result.retarget_residual_m = float(np.median(residual))
            return result
        posed = None if hand == "softhand" else self.posed(g)
        model, control = self.model_and_control(g, parts, hand, posed)
        return run_trial(model, control, self.protocol, None if posed is None else depth_of(posed[1]))

    def model_and_control(self, g: GraspToTest, parts: list, hand: str, posed: tuple | None = None
                          ) -> tuple[mujoco.MjModel, HandControl]:
        """The compiled scene of g with hand (one of HANDS) and how a trial drives that hand."""
        if hand in ROBOTS:
            return self.robot_placed(g, parts, hand)[:2]
        if hand == "softhand":
            model = self.softhand_placed(g, parts)[1]
            return model, softhand_control(model)
        model = self.capsule_scene(g, parts, posed).compile()
        return model, capsule_control(model, self.physics)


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
    spec = runner.softhand_placed(g, parts)[0] if hand == "softhand" else runner.capsule_scene(g, parts)
    with tempfile.TemporaryDirectory() as tmp:  # MuJoCo reads the files to compile the scene
        spec.meshdir = spec.texturedir = tmp
        files = _add_visual(spec, visual, Path(tmp))
        spec.compile()
        xml = spec.to_xml()
    return xml.replace(f'meshdir="{tmp}"', f'meshdir="{assets}"').replace(f'texturedir="{tmp}"',
                                                                         f'texturedir="{assets}"'), files
