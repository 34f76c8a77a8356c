"""The joints a primitive commands: the columns of every task Jacobian, in a stated order.

A primitive of the control basis is built from a `MultibodyPlant`, the joints it commands and the
frames it needs (like pink's tasks, which take a model and frame names, never a robot class).
`CommandedJoints` is that joint list resolved once against the plant: the Joint objects, their
position and velocity indices, limits, and the chains they form toward a frame. Every primitive in
one control law must command the same joints in the same order (the composer stacks their rows).

Supported joints: 1-DOF revolute and prismatic joints (q̇ = v, one coordinate each), so that the
kV Jacobian is ∂/∂q and the closed-form kinematic Hessian (`dexter_drake.control.fields.kinematics`) holds.
Other joint types (ball, planar, floating) are refused with the joint's name and type.

Mimic joints (URDF ``<mimic>``, SDFormat ``<drake:mimic>``; Drake makes them coupler constraints
q_f = ρ·q_l + Δ) are commanded through their leader: a `Coupler` names a follower f and its
leader l, the follower is never a column of its own, and every plant Jacobian is folded onto the
independent coordinates, J = J_full[:, v] with ρ·J_full[:, v_f] added to l's column (`fold`) — the
chain rule of q_f(q_l). The follower's limits bound the leader (ρ·q_l + Δ within [q_f,min, q_f,max],
velocity |ρ|·|q̇_l| ≤ q̇_f,max), and `full_positions` sets q_f from q_l. Drake's Python bindings do
not list a plant's couplers, so the model loader reads them from the file
(`dexter_drake.robots.loading.LoadedRobot.couplers`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, Joint

from dexter_drake.control.errors import ControlError
from dexter_drake.control.fields.kinematics import inboard_joints

SUPPORTED_JOINT_TYPES = ("revolute", "prismatic")


@dataclass(frozen=True)
class Coupler:
    """A mimic joint: q_follower = ratio·q_leader + offset (Drake's coupler constraint).

    Attributes:
        follower: The mimic joint, never a commanded column of its own.
        leader: The joint it follows.
        ratio: ρ = ∂q_follower/∂q_leader (dimensionless for two joints of one kind).
        offset: Δ, in the follower's units (rad or m).
    """

    follower: Joint
    leader: Joint
    ratio: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True, eq=False)
class CommandedJoints:
    """A primitive's commanded joints: `joints[k]` is column k of its Jacobians.

    Build with `CommandedJoints.of(plant, joints)`, which accepts Joint objects or joint names;
    the dataclass's own constructor takes the resolved fields and checks nothing.

    Attributes:
        plant: The finalized plant the joints belong to.
        joints: The commanded joints, in column order.
        q: The joints' indices in the plant's positions (`q[k]` of `joints[k]`).
        v: The joints' indices in the plant's velocities (`v[k]` of `joints[k]`).
        couplers: The mimic joints whose leader is commanded (module docstring).
    """

    plant: MultibodyPlant
    joints: tuple[Joint, ...]
    q: np.ndarray
    v: np.ndarray
    couplers: tuple[Coupler, ...] = ()

    @classmethod
    def of(cls, plant: MultibodyPlant, joints, couplers=()) -> CommandedJoints:
        """Resolve `joints` against `plant`.

        Args:
            plant: The plant, finalized.
            joints: A CommandedJoints (returned as is), or a sequence of Joint objects or unique joint
                names: 1-DOF revolute or prismatic joints, each listed once, in column order.
            couplers: The model's mimic joints (`Coupler`); those whose leader is commanded follow
                it, and a follower among `joints` is refused (command its leader).

        Returns:
            The commanded joints.

        Raises:
            ControlError: A CommandedJoints of another plant; the plant is not finalized; `joints` is
                empty, names no joint or more than one, lists a joint twice, holds a joint that is not
                1-DOF revolute or prismatic, or a follower of a coupler.
        """
        if isinstance(joints, CommandedJoints):
            if joints.plant is not plant:
                raise ControlError("commanded joints belong to another plant")
            return joints
        if not plant.is_finalized():
            raise ControlError("the plant must be finalized before primitives are built on it")
        resolved = tuple(_joint(plant, j) for j in joints)
        if not resolved:
            raise ControlError("a primitive needs at least one commanded joint")
        for joint in resolved:
            if joint.type_name() not in SUPPORTED_JOINT_TYPES or joint.num_velocities() != 1:
                raise ControlError(
                    f"joint '{joint.name()}' is {joint.type_name()}: commanded joints must be 1-DOF "
                    f"{' or '.join(SUPPORTED_JOINT_TYPES)} joints")
        names = [j.index() for j in resolved]
        if len(set(names)) != len(names):
            raise ControlError("a joint is listed twice among the commanded joints")
        followed = []
        for coupler in couplers:
            if coupler.follower.index() in names:
                raise ControlError(f"joint '{coupler.follower.name()}' mimics "
                                 f"'{coupler.leader.name()}': command '{coupler.leader.name()}'")
            if coupler.leader.index() in names and coupler.follower.num_velocities() == 1:
                followed.append(coupler)
        return cls(plant, resolved, np.array([j.position_start() for j in resolved]),
                   np.array([j.velocity_start() for j in resolved]), tuple(followed))

    def fold(self, J_full: np.ndarray) -> np.ndarray:
        """The commanded columns of a plant-velocity Jacobian, folded onto the independent coordinates.

        Each follower's column is added to its leader's times the ratio (∂q_f/∂q_l).

        Args:
            J_full: A Jacobian w.r.t. the plant's velocities, shape (…, nv).

        Returns:
            The commanded columns in order, shape (…, n); a new array (`J_full` is not changed).
        """
        J = J_full[..., self.v]
        for coupler in self.couplers:
            J[..., self.column(coupler.leader)] += (
                coupler.ratio * J_full[..., coupler.follower.velocity_start()])
        return J

    def full_positions(self, q_full: np.ndarray, q_commanded: np.ndarray) -> np.ndarray:
        """The plant's positions with the commanded joints at `q_commanded` and each follower at
        ratio·q_leader + offset.

        Args:
            q_full: The plant's positions (n_q,), changed in place.
            q_commanded: The commanded joints' positions (n,), rad (or m).

        Returns:
            `q_full` itself.
        """
        q_full[self.q] = q_commanded
        for coupler in self.couplers:
            q_full[coupler.follower.position_start()] = (
                coupler.ratio * q_full[coupler.leader.position_start()] + coupler.offset)
        return q_full

    def _followers_bound(self, limits: np.ndarray, follower_lo, follower_hi) -> np.ndarray:
        """`limits` (lower, upper; 2 × n) intersected with the bounds each follower's own put on
        its leader."""
        lo, hi = limits
        for coupler, f_lo, f_hi in zip(self.couplers, follower_lo, follower_hi, strict=True):
            k = self.column(coupler.leader)
            a, b = sorted(((f_lo - coupler.offset) / coupler.ratio,
                           (f_hi - coupler.offset) / coupler.ratio))
            lo[k], hi[k] = max(lo[k], a), min(hi[k], b)
        return np.array([lo, hi])

    def _position_limits(self) -> np.ndarray:
        lo, hi = self.plant.GetPositionLowerLimits(), self.plant.GetPositionUpperLimits()
        limits = np.array([lo[self.q], hi[self.q]])
        if not self.couplers:
            return limits
        f = [c.follower.position_start() for c in self.couplers]
        return self._followers_bound(limits, lo[f], hi[f])

    def __len__(self) -> int:
        return len(self.joints)

    @property
    def names(self) -> list[str]:
        """The commanded joints' names, in column order."""
        return [j.name() for j in self.joints]

    def lower_limits(self) -> np.ndarray:
        """Each commanded joint's lower position limit (a leader's within its followers').

        Returns:
            The limits (n,), rad (or m); −inf where unbounded.
        """
        return self._position_limits()[0]

    def upper_limits(self) -> np.ndarray:
        """Each commanded joint's upper position limit (a leader's within its followers').

        Returns:
            The limits (n,), rad (or m); +inf where unbounded.
        """
        return self._position_limits()[1]

    def velocity_limits(self) -> np.ndarray:
        """Each commanded joint's velocity limit, a leader's within |ρ|·|q̇_l| ≤ q̇_f,max.

        Returns:
            The upper velocity limits (n,), rad/s (or m/s).
        """
        v_max = self.plant.GetVelocityUpperLimits()
        limits = v_max[self.v]
        for coupler in self.couplers:
            k = self.column(coupler.leader)
            if coupler.ratio != 0:
                limits[k] = min(limits[k], v_max[coupler.follower.velocity_start()] / abs(coupler.ratio))
        return limits

    def column(self, joint: Joint) -> int:
        """The column of `joint`.

        Args:
            joint: A plant joint.

        Returns:
            Its column index k.

        Raises:
            ControlError: `joint` is not commanded.
        """
        for k, j in enumerate(self.joints):
            if j.index() == joint.index():
                return k
        raise ControlError(f"joint '{joint.name()}' is not among the commanded joints {self.names}")

    def mask(self, subset=None) -> np.ndarray:
        """Boolean mask over the columns.

        Args:
            subset: Joint objects or names; default every joint.

        Returns:
            A bool array (n,), True at the columns of `subset`.

        Raises:
            ControlError: A joint of `subset` is not commanded, or a name matches no joint or several.
        """
        mask = np.zeros(len(self), dtype=bool)
        if subset is None:
            mask[:] = True
            return mask
        for joint in subset:
            mask[self.column(_joint(self.plant, joint))] = True
        return mask

    def followers_moving(self, frame: Frame) -> list[Joint]:
        """The mimic joints (followers of commanded leaders) on the path from the root to `frame`.

        Args:
            frame: A frame of the plant.

        Returns:
            The followers, in coupler order.
        """
        path = {j.index() for j in inboard_joints(self.plant, frame)}
        return [c.follower for c in self.couplers if c.follower.index() in path]

    def chain_to(self, frame: Frame) -> tuple[list[Joint], np.ndarray]:
        """The commanded joints that move `frame`, root to tip, and their columns.

        Commanded joints off the path are absent (their Jacobian columns are zero); joints on the
        path that are not commanded are held.

        Args:
            frame: A frame of the plant.

        Returns:
            (chain, columns): the joints root to tip, and their column indices (an int array).

        Raises:
            ControlError: No commanded joint moves the frame.
        """
        chain = [j for j in inboard_joints(self.plant, frame)
                 if any(j.index() == c.index() for c in self.joints)]

        if not chain:
            raise ControlError(f"no commanded joint moves frame '{frame.name()}' "
                             f"(commanded: {', '.join(self.names)})")
        return chain, np.array([self.column(j) for j in chain])


def _joint(plant: MultibodyPlant, joint) -> Joint:
    if isinstance(joint, str):
        matches = [plant.get_joint(i) for i in plant.GetJointIndices()
                   if plant.get_joint(i).name() == joint]
        if len(matches) != 1:
            raise ControlError(f"{'no' if not matches else 'more than one'} joint named '{joint}'")
        return matches[0]
    if not isinstance(joint, Joint):
        raise ControlError(f"not a joint: {joint!r}")
    return joint

