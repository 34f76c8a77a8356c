"""Dexter as one configuration of the control basis: its commanded joints and the frames it uses.

`dexter_drake.control` knows no robot: a primitive is built from a plant, the joints it
commands and the frames it needs. This module names Dexter's (`dexter_drake.dexter.robot`): the 16
velocity-commanded joints in the station's command order (left arm j1..j7, right arm j1..j7, head
pan, tilt), the WAM flanges, the hands' palm and grasp frames, the stereo cameras, the objects the
hands may touch. `DexterControl(plant)` builds every primitive the paper's laws use with Dexter's
settings; `STANDARD_PRIMITIVES` is what a law string refers to.
"""

from __future__ import annotations

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, Joint

from dexter_drake.control.fields.joints import CommandedJoints
from dexter_drake.control.fields.kinematics import ChainKinematics
from dexter_drake.control.law.registry import PrimitiveRegistry
from dexter_drake.control.primitives.collision import CollisionAvoidance
from dexter_drake.control.primitives.gaze import GazeController
from dexter_drake.control.primitives.localizability import VisualConditioningController
from dexter_drake.control.primitives.manipulability import ManipulabilityController
from dexter_drake.control.primitives.orientation import OrientationController
from dexter_drake.control.primitives.position import PointTarget, PositionController
from dexter_drake.control.primitives.range_of_motion import RangeOfMotionController
from dexter_drake.control.primitives.wrench_closure import WrenchClosure
from dexter_drake.dexter.robot import ARM_JOINTS, BARRETT_HAND, HEAD_JOINTS, DexterIndices

SIDES = ("left", "right")
CAMERAS = ("left_camera", "right_camera")
# Bodies the hands must touch to grasp: not obstacles for φ_obs.
GRASPED_BODIES = ("box", "small_object")


def arm_chain(plant: MultibodyPlant, arm) -> ChainKinematics:
    """The WAM's flange w.r.t. j1..j7, measured in the world (κ_m does not depend on the frame)."""
    return ChainKinematics(
        plant, plant.GetFrameByName("flange", arm), [plant.GetJointByName(j, arm) for j in ARM_JOINTS]
    )


class DexterControl:
    """Dexter's joints and frames in `plant`, and its primitives with the paper's settings."""

    def __init__(self, plant: MultibodyPlant):
        self.plant = plant
        self.indices = DexterIndices.from_plant(plant)
        joints = [j for side in SIDES for j in self.arm_joints(side)] + self.head_joints()
        self.joints = CommandedJoints.of(plant, joints)

    # Names --------------------------------------------------------------------------------------
    def arm_joints(self, side: str) -> list[Joint]:
        return [self.plant.GetJointByName(j, self.indices.arm(side)) for j in ARM_JOINTS]

    def head_joints(self) -> list[Joint]:
        return [self.plant.GetJointByName(j, self.indices.head) for j in HEAD_JOINTS]

    def flange(self, side: str) -> Frame:
        return self.plant.GetFrameByName("flange", self.indices.arm(side))

    def hand_frame(self, side: str, name: str) -> Frame:
        """A frame of the `side` hand: "palm_surface", "grasp_point", "mount", …"""
        return self.plant.GetFrameByName(name, self.indices.hand(side))

    def cameras(self, names=CAMERAS) -> list[Frame]:
        return [self.plant.GetFrameByName(c, self.indices.head) for c in names]

    def palm_targets(self, sides=SIDES) -> list[PointTarget]:
        """Both palms' poses (position and orientation): the bimanual reach's φ_pos targets."""
        return [PointTarget(self.hand_frame(s, "palm_surface"), orientation=True) for s in sides]

    def _sides(self, arms: str) -> tuple[str, ...]:
        sides = {"both": SIDES, "left": ("left",), "right": ("right",)}
        if arms not in sides:
            raise ValueError(f"arms must be 'left', 'right' or 'both', got {arms!r}")
        return sides[arms]

    # Primitives ---------------------------------------------------------------------------------
    def kc(self, arms: str = "both", gain: float = 5.0, name: str = "kc") -> ManipulabilityController:
        """φ_kc on κ_m of one flange, or the mean of both (Sec. VI-B)."""
        return ManipulabilityController(self.plant, self.joints,
                                        [self.flange(s) for s in self._sides(arms)], gain=gain, name=name)

    def rom(self, arms: str = "both", gain: float = 2.0, name: str = "rom") -> RangeOfMotionController:
        """φ_rom over the arm joints (the head is left to φ_vc)."""
        subset = [j for s in self._sides(arms) for j in self.arm_joints(s)]
        return RangeOfMotionController(self.plant, self.joints, subset=subset, gain=gain, name=name)

    def pos(self, targets: list[PointTarget], **kwargs) -> PositionController:
        kwargs.setdefault("name", "pos")
        return PositionController(self.plant, self.joints, targets, **kwargs)

    def vc(self, feature_frame: Frame, p_BF, arms: str | None = None,
           **kwargs) -> VisualConditioningController:
        """φ_vc on the feature; `arms` None: every arm and head joint, else those arms' joints."""
        subset = None if arms is None else [j for s in self._sides(arms) for j in self.arm_joints(s)]
        kwargs.setdefault("name", "vc")
        return VisualConditioningController(self.plant, self.joints, feature_frame, p_BF,
                                            self.cameras(), subset=subset, **kwargs)

    def track(self, feature_frame: Frame, p_BF, cameras=CAMERAS, **kwargs) -> GazeController:
        """φ_track with the head's pan and tilt."""
        kwargs.setdefault("name", "track")
        return GazeController(self.plant, self.joints, feature_frame, p_BF, self.cameras(cameras),
                              subset=self.head_joints(), **kwargs)

    def orient(self, frame: Frame, **kwargs) -> OrientationController:
        kwargs.setdefault("name", "orient")
        return OrientationController(self.plant, self.joints, frame, **kwargs)

    def obs(self, **kwargs) -> CollisionAvoidance:
        """φ_obs; the box and the small object are not obstacles (the hands grasp them)."""
        kwargs.setdefault("ignored_bodies", [self.plant.GetBodyByName(n) for n in GRASPED_BODIES
                                             if self.plant.HasBodyNamed(n)])
        kwargs.setdefault("name", "obs")
        return CollisionAvoidance(self.plant, self.joints, **kwargs)

    def wc(self, scene_graph_inspector, object_body, hands: str = "both", **kwargs):
        """φ_wc of the BarrettHands on `object_body`."""
        palms = {s: self.hand_frame(s, "palm_surface") for s in SIDES}
        bodies = {s: self.plant.GetBodyIndices(self.indices.hand(s)) for s in SIDES}
        kwargs.setdefault("name", "wc")
        return WrenchClosure(self.plant, self.joints, scene_graph_inspector, object_body, palms=palms,
                             hand_bodies=bodies, hand=BARRETT_HAND, hands=hands, **kwargs)


def _given(**values) -> dict:
    """The law parameters that are given (not None), as constructor keywords."""
    return {k: v for k, v in values.items() if v is not None}


def _kc(station, *, gain: float | None = None) -> ManipulabilityController:
    """φ_kc, kinematic conditioning: ascend the mean κ_m of both arms."""
    return DexterControl(station.plant).kc("both", **_given(gain=gain))


def _rom(station, *, gain: float | None = None) -> RangeOfMotionController:
    """φ_rom, range of motion: descend c_rom of the 14 arm joints."""
    return DexterControl(station.plant).rom(**_given(gain=gain))


def _palms_pos(station, *, gain: float | None = None, max_speed: float | None = None) -> PositionController:
    """φ_pos, both palms' poses (position gain `gain`, 1/s)."""
    dexter = DexterControl(station.plant)
    return dexter.pos(dexter.palm_targets(), **_given(kp=gain, max_speed=max_speed))


def _left_hand_vc(station, *, gain: float | None = None) -> VisualConditioningController:
    """φ_vc, visual conditioning: ascend the MoL of a point held in the left hand."""
    dexter = DexterControl(station.plant)
    return dexter.vc(dexter.hand_frame("left", "grasp_point"), [0.0, 0.0, 0.0], **_given(gain=gain))


def _obs(station) -> CollisionAvoidance:
    """φ_obs, self-collision and table avoidance."""
    return DexterControl(station.plant).obs()


def _box_wc(station) -> WrenchClosure:
    """φ_wc, wrench-closure grasp of the box."""
    return DexterControl(station.plant).wc(station.scene_graph.model_inspector(), station.box)


STANDARD_PRIMITIVES = PrimitiveRegistry({
    "kc": _kc,
    "rom": _rom,
    "pos": _palms_pos,
    "vc": _left_hand_vc,
    "obs": _obs,
    "wc": _box_wc,
})
"""φ_name with the standard settings for a station's Dexter — what a law string refers to.

φ_kc on the mean κ_m of both arms, φ_rom on the 14 arm joints, φ_pos on both palms (reference
poses on its ``reference`` input), φ_vc on a point held in the left hand with every arm and head
joint, φ_obs on the scene graph's signed distances, φ_wc on the contacts with the box. A law may
set ``gain`` of kc, rom, pos (and its ``max_speed``) and vc, and any level's ``weight`` and
``damping`` (the registry's one parameter mechanism, shared with `reach`). Call it as
``STANDARD_PRIMITIVES(name, station)``; experiments that need other settings extend it
(`PrimitiveRegistry.extended`) or call `DexterControl` directly.
"""
