"""Dexter's model instances and joint orderings, looked up by name in a MultibodyPlant.

Every check and controller addresses the robot through these names: model instances whose names end
in ``left_arm``, ``right_arm``, ``left_hand``, ``right_hand`` and ``head``; arm joints ``j1`` …
``j7``, arm frames ``base`` (DH frame 0) and ``flange`` (DH frame 7); head joints ``pan`` and
``tilt``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from dexter_drake.control.primitives.wrench_closure import HandPreshapes

ARMS = ("left_arm", "right_arm")
HANDS = ("left_hand", "right_hand")
ARM_JOINTS = tuple(f"j{i}" for i in range(1, 8))
HEAD_JOINTS = ("pan", "tilt")
HAND_ACTUATED_JOINTS = ("f1_spread", "f1_proximal", "f2_proximal", "f3_proximal")
# The BarrettHand's commands (rad, in HAND_ACTUATED_JOINTS' order) for φ_wc. The fingers reach
# ≈ 0.16 m beyond the palm, so the bimanual paddle grasp curls them behind the palm plane
# (proximal 1.7 rad) and presses with the palm pad and the tops of F1's and F2's proximal links and
# F3's knuckle (5.4 mm proud of the palm). One hand closes its fingers past contact: the proximal
# PD saturates at its 1.5 N·m effort, the squeeze.
BARRETT_HAND = HandPreshapes(
    open=(0.0, 0.0, 0.0, 0.0),
    paddle=(0.0, 1.7, 1.7, 1.7),
    closed=(0.0, 2.2, 2.2, 2.2),
    palm_normal_links=("palm", "f1_prox_link", "f2_prox_link"),
)

# The robot's velocity-commanded joints, in the order of the station's `joint_velocity_command`:
# left arm j1..j7, right arm j1..j7, head pan, tilt.
COMMANDED_JOINT_COUNT = 2 * len(ARM_JOINTS) + len(HEAD_JOINTS)


def find_model_instance(plant: MultibodyPlant, suffix: str) -> ModelInstanceIndex:
    """The one model instance whose name ends in `suffix` (e.g. ``dexter::left_arm``)."""
    matches = [
        ModelInstanceIndex(i)
        for i in range(plant.num_model_instances())
        if plant.GetModelInstanceName(ModelInstanceIndex(i)).endswith(suffix)
    ]
    if len(matches) != 1:
        raise ValueError(f"expected one model instance named '*{suffix}', found {len(matches)}")
    return matches[0]


@dataclass(frozen=True)
class DexterIndices:
    """Where Dexter's parts sit in a plant: model instances and velocity/position indices."""

    left_arm: ModelInstanceIndex
    right_arm: ModelInstanceIndex
    left_hand: ModelInstanceIndex
    right_hand: ModelInstanceIndex
    head: ModelInstanceIndex
    commanded_q: np.ndarray  # position indices of the 16 velocity-commanded joints
    commanded_v: np.ndarray  # velocity indices of the same joints

    @classmethod
    def from_plant(cls, plant: MultibodyPlant) -> DexterIndices:
        instances = {name: find_model_instance(plant, name) for name in (*ARMS, *HANDS, "head")}
        joints = [plant.GetJointByName(j, instances[arm]) for arm in ARMS for j in ARM_JOINTS]
        joints += [plant.GetJointByName(j, instances["head"]) for j in HEAD_JOINTS]
        return cls(
            commanded_q=np.array([j.position_start() for j in joints]),
            commanded_v=np.array([j.velocity_start() for j in joints]),
            **instances,
        )

    def arm(self, side: str) -> ModelInstanceIndex:
        return {"left": self.left_arm, "right": self.right_arm}[side]

    def hand(self, side: str) -> ModelInstanceIndex:
        return {"left": self.left_hand, "right": self.right_hand}[side]




def commanded_velocity_limits(plant: MultibodyPlant) -> np.ndarray:
    """Velocity limits of the 16 velocity-commanded joints (from the SDF), in command order."""
    idx = DexterIndices.from_plant(plant)
    return plant.GetVelocityUpperLimits()[idx.commanded_v]
