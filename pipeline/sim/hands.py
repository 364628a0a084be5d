"""The trial hands, one entry each in HANDS: the name params and tables give it, the label the report shows, and how
a trial places it at a grasp (its model, where MANO's landmarks sit on it, how the trial drives it). A new hand is
one entry here and its test; nothing else names a hand."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from pipeline.sim.capsule_hand import capsule_hand
from pipeline.sim.robots import RobotHand
from pipeline.sim.scene import add_capsule_hand, add_object, capsule_control, new_spec
from pipeline.sim.softhand import add_softhand, softhand_control, softhand_pose
from pipeline.sim.trial import HandControl, deepest_contact, geom_owners, withdrawn

if TYPE_CHECKING:
    from pipeline.sim.runner import GraspToTest, MeshDepth, TrialRunner


@dataclass(frozen=True)
class PlacedHand:
    """A hand placed at a grasp beside the object: the compiled scene and how a trial drives the hand."""

    model: mujoco.MjModel
    control: HandControl
    spec: mujoco.MjSpec | None = None  # the scene as built, for the viewer (None: not saved as MJCF)
    depth: float | None = None  # m the hand's mesh lies inside the object (None: the trial reads its geoms')
    residual_m: float = math.nan  # median fingertip distance to MANO's after retargeting (robot hands)


Place = Callable[["TrialRunner", "GraspToTest", list, "MeshDepth | None"], PlacedHand]


@dataclass(frozen=True)
class TrialHand:
    """One hand the trials can use."""

    name: str  # in simulate.hands and the trials table
    label: str  # in the report's tables
    place: Place  # (runner, grasp, collision parts, mesh depth or None) -> PlacedHand
    robot: RobotHand | None = None  # a Menagerie model, read from simulate.menagerie_root

    @property
    def built_in(self) -> bool:
        """Whether the hand needs no model files (and its scenes can be saved for the viewer)."""
        return self.robot is None


def capsule_spec(runner: TrialRunner, posed: tuple[np.ndarray, np.ndarray], parts: list) -> mujoco.MjSpec:
    """The MANO-capsule hand at the pose posed (joints [21, 3], vertices [778, 3]) with the object."""
    bones, hinges = capsule_hand(*posed, runner.owner, runner.side)
    spec = new_spec(runner.physics)
    add_capsule_hand(spec, bones, hinges, runner.physics)
    add_object(spec, parts, runner.physics)
    return spec


def _place_capsule(runner: TrialRunner, g: GraspToTest, parts: list, depth_of: MeshDepth | None) -> PlacedHand:
    """The posed hand layer's capsules, driven by position servos; its depth is its mesh's."""
    posed = runner.posed(g)
    spec = capsule_spec(runner, posed, parts)
    model = spec.compile()
    return PlacedHand(model, capsule_control(model, runner.physics), spec,
                  None if depth_of is None else depth_of(posed[1]))


def softhand_spec(runner: TrialRunner, position: np.ndarray, rotation: np.ndarray, parts: list,
                  withdraw: float = 0.0) -> mujoco.MjSpec:
    """The SoftHand at its palm frame (position [3], rotation [3, 3]), moved withdraw metres back along its
    palm's normal, with the object."""
    spec = new_spec(runner.physics)
    add_softhand(spec, position - withdraw * rotation[:, 1], rotation, runner.physics, runner.softhand)
    add_object(spec, parts, runner.physics)
    return spec


def _place_softhand(runner: TrialRunner, g: GraspToTest, parts: list, depth_of: MeshDepth | None) -> PlacedHand:
    """The SoftHand at MANO's palm frame, withdrawn along its palm's normal (5 mm steps, up to
    softhand.max_withdraw) until the open hand is no deeper in the object than the protocol allows: it is larger
    than MANO's hand and its straight open fingers can cut through an object that MANO's curled ones wrap."""
    position, rotation = softhand_pose(runner.posed(g)[0], runner.side, runner.softhand.tilt_deg)

    def place(back: float) -> tuple[mujoco.MjSpec, mujoco.MjModel, mujoco.MjData]:
        spec = softhand_spec(runner, position, rotation, parts, back)
        model = spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        return spec, model, data

    spec, model, _ = withdrawn(place, lambda p: deepest_contact(p[1], p[2], geom_owners(p[1])),
                               runner.protocol.max_penetration_m, runner.softhand.max_withdraw)
    return PlacedHand(model, softhand_control(model), spec)


def _place_robot(robot: RobotHand, runner: TrialRunner, g: GraspToTest, parts: list,
                 depth_of: MeshDepth | None) -> PlacedHand:
    """A Menagerie hand retargeted to the grasp (pipeline.sim.robot_rig), driven by its own actuators."""
    joints21 = runner.posed(g)[0]
    position, frame = softhand_pose(joints21, runner.side, 0.0)
    model, control, residual = runner.rig(robot).placed(joints21, position, frame, parts)
    return PlacedHand(model, control, residual_m=float(np.median(residual)))


def _robot_hand(robot: RobotHand, label: str) -> TrialHand:
    """The trial hand of a Menagerie model."""
    return TrialHand(robot.name, label, partial(_place_robot, robot), robot)


MANO_CAPSULE = TrialHand("mano_capsule", "MANO-capsule", _place_capsule)
SOFTHAND = TrialHand("softhand", "SoftHand-like", _place_softhand)  # stands in for the paper's QB SoftHand
# Shadow's MANO palm frame is its rh_palm body's (-x, -y, z) at the body's origin (the wrist joint's axis, 3.4 cm
# above the forearm's end); its forearm does not collide, its two wrist joints stay at 0.
SHADOW = _robot_hand(RobotHand(
    "shadow", "shadow_hand/right_hand.xml", "rh_forearm", "rh_palm",
    ((-1, 0, 0), (0, -1, 0), (0, 0, 1)), (0.0, 0.0, 0.0),
    {"thumb": ("rh_thdistal", (0, 0, 0.03)), "index": ("rh_ffdistal", (0, 0, 0.026)),
     "middle": ("rh_mfdistal", (0, 0, 0.026)), "ring": ("rh_rfdistal", (0, 0, 0.026)),
     "pinky": ("rh_lfdistal", (0, 0, 0.026))},
    {"rh_ffmiddle": 2, "rh_ffdistal": 3, "rh_mfmiddle": 5, "rh_mfdistal": 6, "rh_lfmiddle": 8, "rh_lfdistal": 9,
     "rh_rfmiddle": 11, "rh_rfdistal": 12, "rh_thdistal": 15},
    {"rh_th": "thumb", "rh_ff": "index", "rh_mf": "middle", "rh_rf": "ring", "rh_lf": "pinky"},
    locked=("rh_WRJ1", "rh_WRJ2"), hidden=("rh_forearm",), actuator_gain=10.0, link_weight=0.3), "Shadow Hand")
# The Allegro's palm body has its origin at the base of the middle finger: MANO's palm frame is its (-y, x, z)
# 9.5 cm below it. Its thumb, first, middle and ring fingers take MANO's thumb, index, middle and ring; MANO's
# little finger has no counterpart.
ALLEGRO = _robot_hand(RobotHand(
    "allegro", "wonik_allegro/right_hand.xml", "palm", "palm",
    ((0, -1, 0), (1, 0, 0), (0, 0, 1)), (0.0, 0.0, -0.095),
    {"thumb": ("th_tip", (0, 0, 0.045)), "index": ("ff_tip", (0, 0, 0.03)), "middle": ("mf_tip", (0, 0, 0.03)),
     "ring": ("rf_tip", (0, 0, 0.03))},
    {"ff_medial": 2, "ff_distal": 3, "mf_medial": 5, "mf_distal": 6, "rf_medial": 11, "rf_distal": 12,
     "th_distal": 15},
    {"th_": "thumb", "ff_": "index", "mf_": "middle", "rf_": "ring"}, actuator_gain=2.0), "Allegro Hand")
HANDS = {hand.name: hand for hand in (MANO_CAPSULE, SOFTHAND, SHADOW, ALLEGRO)}
BUILT_IN = tuple(name for name, hand in HANDS.items() if hand.built_in)  # the hands that need no model files
ROBOTS = {name: hand.robot for name, hand in HANDS.items() if hand.robot is not None}  # Menagerie's, by name
