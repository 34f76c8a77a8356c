"""The joints a primitive commands: the columns of every task Jacobian, in a stated order.

A primitive of the control basis is built from a `MultibodyPlant`, the joints it commands and the
frames it needs (like pink's tasks, which take a model and frame names, never a robot class).
`CommandedJoints` is that joint list resolved once against the plant: the Joint objects, their
position and velocity indices, limits, and the chains they form toward a frame. Every primitive in
one control law must command the same joints in the same order (the composer stacks their rows).

Supported joints: 1-DOF revolute and prismatic joints (q̇ = v, one coordinate each), so that the
kV Jacobian is ∂/∂q and the closed-form kinematic Hessian (`dexter_drake.control.kinematics`) holds.
Other joint types (ball, planar, floating) are refused with the joint's name and type.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, Joint

from dexter_drake.control.kinematics import inboard_joints

SUPPORTED_JOINT_TYPES = ("revolute", "prismatic")


@dataclass(frozen=True, eq=False)
class CommandedJoints:
    """A primitive's commanded joints: `joints[k]` is column k of its Jacobians.

    q and v are the joints' indices in the plant's positions and velocities (`q[k]`, `v[k]`).
    Build with `CommandedJoints.of(plant, joints)`, which accepts Joint objects or joint names.
    """

    plant: MultibodyPlant
    joints: tuple[Joint, ...]
    q: np.ndarray
    v: np.ndarray

    @classmethod
    def of(cls, plant: MultibodyPlant, joints) -> CommandedJoints:
        """Resolve `joints` (a CommandedJoints, or a sequence of Joint or unique joint names)."""
        if isinstance(joints, CommandedJoints):
            if joints.plant is not plant:
                raise ValueError("commanded joints belong to another plant")
            return joints
        if not plant.is_finalized():
            raise ValueError("the plant must be finalized before primitives are built on it")
        resolved = tuple(_joint(plant, j) for j in joints)
        if not resolved:
            raise ValueError("a primitive needs at least one commanded joint")
        for joint in resolved:
            if joint.type_name() not in SUPPORTED_JOINT_TYPES or joint.num_velocities() != 1:
                raise ValueError(
                    f"joint '{joint.name()}' is {joint.type_name()}: commanded joints must be 1-DOF "
                    f"{' or '.join(SUPPORTED_JOINT_TYPES)} joints")
        names = [j.index() for j in resolved]
        if len(set(names)) != len(names):
            raise ValueError("a joint is listed twice among the commanded joints")
        return cls(plant, resolved, np.array([j.position_start() for j in resolved]),
                   np.array([j.velocity_start() for j in resolved]))

    def __len__(self) -> int:
        return len(self.joints)

    @property
    def names(self) -> list[str]:
        return [j.name() for j in self.joints]

    def lower_limits(self) -> np.ndarray:
        return self.plant.GetPositionLowerLimits()[self.q]

    def upper_limits(self) -> np.ndarray:
        return self.plant.GetPositionUpperLimits()[self.q]

    def velocity_limits(self) -> np.ndarray:
        return self.plant.GetVelocityUpperLimits()[self.v]

    def column(self, joint: Joint) -> int:
        """The column of `joint` (ValueError if it is not commanded)."""
        for k, j in enumerate(self.joints):
            if j.index() == joint.index():
                return k
        raise ValueError(f"joint '{joint.name()}' is not among the commanded joints {self.names}")

    def mask(self, subset=None) -> np.ndarray:
        """Boolean mask over the columns: `subset` (Joint objects or names; default every joint)."""
        mask = np.zeros(len(self), dtype=bool)
        if subset is None:
            mask[:] = True
            return mask
        for joint in subset:
            mask[self.column(_joint(self.plant, joint))] = True
        return mask

    def chain_to(self, frame: Frame) -> tuple[list[Joint], np.ndarray]:
        """The commanded joints that move `frame`, root to tip, and their columns.

        Commanded joints off the path are absent (their Jacobian columns are zero); joints on the
        path that are not commanded are held. Raises ValueError if none moves the frame.
        """
        chain = [j for j in inboard_joints(self.plant, frame)
                 if any(j.index() == c.index() for c in self.joints)]
        if not chain:
            raise ValueError(f"no commanded joint moves frame '{frame.name()}' "
                             f"(commanded: {', '.join(self.names)})")
        return chain, np.array([self.column(j) for j in chain])


def _joint(plant: MultibodyPlant, joint) -> Joint:
    if isinstance(joint, str):
        matches = [plant.get_joint(i) for i in plant.GetJointIndices()
                   if plant.get_joint(i).name() == joint]
        if len(matches) != 1:
            raise ValueError(f"{'no' if not matches else 'more than one'} joint named '{joint}'")
        return matches[0]
    if not isinstance(joint, Joint):
        raise ValueError(f"not a joint: {joint!r}")
    return joint

