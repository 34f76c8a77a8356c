"""Jacobians and closed-form kinematic Hessians of serial chains on a Drake ``MultibodyPlant``.

The controllers need, at every tick, the Jacobian J of a frame (or point) w.r.t. the joints they
control and its derivative ∂J/∂q for the gradient of the measure of manipulability
(``dexter_drake.control.fields``). Drake gives J in one call (``CalcJacobianSpatialVelocity``);
∂J/∂q comes here in closed form from J's columns alone — no AutoDiff, no finite differences.

Conventions (Drake's):

- A spatial Jacobian is 6 × n, **angular rows first**: V_AP = [ω_AE; v_AP] = J_AP · v, measured in
  frame A and expressed in A (A = the world W unless given).
- The controlled chain is a list of revolute or prismatic joints in root-to-tip order; its columns are picked
  out of the plant's full kV Jacobian by velocity index, so the chain may live in a larger plant
  (two arms, a head, hands).
- The Hessian is an array H of shape (n, 6, n) with ``H[i] = ∂J/∂q_i`` (so ``H[i, :, j]`` is
  ∂J_j/∂q_i). It is symmetric in the sense ``H[i, :, j] == H[j, :, i]`` only for the linear rows.

Assumption: for a revolute or prismatic joint q̇ = v (one coordinate, one rate), so the kV
Jacobian is the kQdot Jacobian and ∂J/∂q is a derivative w.r.t. the joint coordinates. The
constructor checks this. A prismatic joint's column is [0; a] (a its unit axis): the Hessian's two
cases below hold for it unchanged (ω_i = 0 where i is prismatic: it moves nothing's direction,
and translates P and every outboard axis point alike).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable, Joint
from pydrake.systems.framework import Context

from dexter_drake.control.errors import ControlError


def velocity_indices(joints: Sequence[Joint]) -> np.ndarray:
    """The plant's generalized-velocity indices of ``joints``, in the given order.

    Args:
        joints: Joints of one plant (any number of velocities each).

    Returns:
        The indices, an int array, each joint's velocities in turn.
    """
    starts = [range(j.velocity_start(), j.velocity_start() + j.num_velocities()) for j in joints]
    return np.array([v for span in starts for v in span], dtype=int)


def inboard_joints(plant: MultibodyPlant, frame: Frame) -> list[Joint]:
    """The joints on the path from the world to ``frame``'s body, in root-to-tip order.

    Args:
        plant: The plant.
        frame: A frame of the plant.

    Returns:
        The joints, root to tip (empty for a frame of the world body).
    """
    inboard = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        inboard[joint.child_body().index()] = joint
    path = []
    body = frame.body()
    while body.index() in inboard:
        joint = inboard[body.index()]
        path.append(joint)
        body = joint.parent_body()
    return path[::-1]


class ChainKinematics:
    """Pose, Jacobian and Hessian of a point P fixed in frame E w.r.t. a chain of 1-DOF joints.

    The chain may be part of a larger plant; other joints are held and their columns dropped.
    Quantities are measured and expressed in ``frame_A`` (default W), which must not move with
    these joints. Every method reads a plant ``context`` whose positions the caller set (keep a
    private scratch context, never the diagram's); none writes into it.

    Args:
        plant: The plant, finalized.
        frame_E: The frame E that P is fixed in.
        joints: The controlled joints, root to tip, all inboard of E: revolute or prismatic (the
            Hessian assumes q̇ = v, one coordinate per joint).
        p_EP: P's position in E (3,), m; default E's origin. Keyword-only.
        frame_A: The measured-in and expressed-in frame A; default the world W. Keyword-only.

    Raises:
        ControlError: A joint is not revolute or prismatic, is not inboard of E, is out of
            root-to-tip order, or moves frame A.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        frame_E: Frame,
        joints: Sequence[Joint],
        *,
        p_EP: np.ndarray | None = None,
        frame_A: Frame | None = None,
    ):
        self.plant = plant
        self.frame_E = frame_E
        self.frame_A = plant.world_frame() if frame_A is None else frame_A
        self.p_EP = np.zeros(3) if p_EP is None else np.asarray(p_EP, dtype=float).reshape(3)
        self.joints = tuple(joints)
        for joint in self.joints:
            if joint.type_name() not in ("revolute", "prismatic"):
                raise ControlError(
                    f"joint '{joint.name()}' is {joint.type_name()}, not revolute or prismatic: the"
                    " closed-form Hessian needs one coordinate per joint with q̇ = v"
                )
        path = [joint.index() for joint in inboard_joints(plant, frame_E)]
        chain = [joint.index() for joint in self.joints]
        for joint in self.joints:
            if joint.index() not in path:
                raise ControlError(f"joint '{joint.name()}' does not move frame '{frame_E.name()}'")
        if sorted(chain, key=path.index) != chain:
            raise ControlError("joints must be listed root to tip along the chain to frame_E")
        for joint in inboard_joints(plant, self.frame_A):
            if joint.index() in chain:
                raise ControlError(f"joint '{joint.name()}' moves the measured-in frame_A")
        self.velocity_indices = velocity_indices(self.joints)
        # A basic slice (a view) where the chain's velocities are contiguous, as in one arm.
        v = self.velocity_indices
        contiguous = v.size > 0 and np.array_equal(v, np.arange(v[0], v[0] + v.size))
        self._columns = slice(int(v[0]), int(v[0]) + v.size) if contiguous else v

    @property
    def num_joints(self) -> int:
        """n, the number of controlled joints (the Jacobians' columns)."""
        return len(self.joints)

    def pose(self, context: Context) -> RigidTransform:
        """X_AE: pose of frame E in frame A.

        Args:
            context: A plant context whose positions the caller set (not written).

        Returns:
            X_AE.
        """
        return self.plant.CalcRelativeTransform(context, self.frame_A, self.frame_E)

    def point(self, context: Context) -> np.ndarray:
        """p_AP: position of P in A.

        Args:
            context: A plant context whose positions the caller set (not written).

        Returns:
            p_AP (3,), m, expressed in A.
        """
        p = self.plant.CalcPointsPositions(context, self.frame_E, self.p_EP, self.frame_A)
        return p[:, 0]

    def jacobian(self, context: Context) -> np.ndarray:
        """J_AP: V_AP = J_AP · q̇_chain, expressed in A.

        Args:
            context: A plant context whose positions the caller set (not written).

        Returns:
            J_AP, shape (6, n), [ω_AE; v_AP]: rad/rad and m/rad (per m for prismatic joints).
        """
        J = self.plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, self.frame_E, self.p_EP, self.frame_A, self.frame_A
        )
        return J[:, self._columns]

    def translational_jacobian(
        self, context: Context, p_EQ: np.ndarray | None = None
    ) -> np.ndarray:
        """Jv_AQ of the point Q at p_EQ in E (default P), expressed in A.

        Args:
            context: A plant context whose positions the caller set (not written).
            p_EQ: Q's position in E (3,), m; default p_EP.

        Returns:
            Jv_AQ, shape (3, n), m/rad.
        """
        p = self.p_EP if p_EQ is None else np.asarray(p_EQ, dtype=float).reshape(3)
        Jv = self.plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, self.frame_E, p, self.frame_A, self.frame_A
        )
        return Jv[:, self._columns]

    def hessian(self, context: Context, J: np.ndarray | None = None) -> np.ndarray:
        """∂J_AP/∂q, H[i] = ∂J/∂q_i (see ``revolute_chain_hessian``).

        The translational Hessian of P is ``H[:, 3:, :]``.

        Args:
            context: A plant context whose positions the caller set (not written).
            J: J_AP from ``jacobian`` at this context, to skip recomputing it.

        Returns:
            H, shape (n, 6, n).
        """
        return revolute_chain_hessian(self.jacobian(context) if J is None else J)


def relative_jacobian(
    plant: MultibodyPlant,
    context: Context,
    frame_A: Frame,
    frame_B: Frame,
    joints: Sequence[Joint],
    p_BQ: np.ndarray | None = None,
    frame_E: Frame | None = None,
) -> np.ndarray:
    """J_AQ (6 × k): spatial velocity of point Q of B (at p_BQ, default Bo) measured in A.

    For two hands on two arms of one plant, both moving: V_AQ = J_AQ · v[joints], with

        ω_AB   = ω_WB − ω_WA,
        v_AQ   = v_WQ − v_WAq = v_WQ − v_WAo − ω_WA × p_AoQ   (Aq: the point of A at Q),

    i.e. J_AQ = J_WQ − J_WAq, the point-shifted difference of the two world Jacobians, expressed in
    frame E (default W). Drake computes it in one call when frame_A is the measured-in frame.
    Holding the relative pose of the hands is J_AQ · q̇ = 0.

    Pitfall: v_AQ is the derivative *in A* of p_AQ; expressed in W it is R_WA · d/dt(p_AQ_A), not
    d/dt(p_WQ − p_WA).

    Args:
        plant: The plant.
        context: A plant context at the configuration (not written).
        frame_A: The measured-in frame A (it may move).
        frame_B: The frame B that Q is fixed in.
        joints: The joints whose velocity columns are kept (e.g. both arms' joints, any joint type).
        p_BQ: Q's position in B (3,), m; default B's origin.
        frame_E: The expressed-in frame E; default the world W.

    Returns:
        J_AQ, shape (6, k), [ω_AB; v_AQ], k the joints' velocities.
    """
    p = np.zeros(3) if p_BQ is None else np.asarray(p_BQ, dtype=float).reshape(3)
    E = plant.world_frame() if frame_E is None else frame_E
    J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame_B, p, frame_A, E)
    return J[:, velocity_indices(joints)]


# vec(S(ω)) = _SKEW @ ω, with S(ω) the 3 × 3 cross-product matrix: S(ω)_ab = −ε_abc ω_c.
_SKEW = np.zeros((3, 3, 3))
_SKEW[1, 2, 0] = _SKEW[2, 0, 1] = _SKEW[0, 1, 2] = -1.0
_SKEW[2, 1, 0] = _SKEW[0, 2, 1] = _SKEW[1, 0, 2] = 1.0
_SKEW = _SKEW.reshape(9, 3)


@lru_cache(maxsize=16)
def _triangle_masks(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(i ≤ j, i > j) masks shaped (n, 1, n) to broadcast over H's middle axis."""
    upper = np.triu(np.ones((n, n)))[:, None, :]
    return upper, 1.0 - upper


def revolute_chain_hessian(J: np.ndarray) -> np.ndarray:
    """Kinematic Hessian ∂J/∂q of a revolute chain from its 6 × n spatial Jacobian J = [ω; v].

    The geometric Hessian of Haviland & Corke, "Manipulator Differential Kinematics, Part II"
    (2022), in Drake's angular-first layout (re-derived here; the tests check it against central
    differences of Drake's Jacobian, the benchmark against AutoDiff). With column j of J being
    [ω_j; v_j] = [ω_j; ω_j × (p_P − o_j)] (unit axis ω_j of joint j, o_j a point on it):

        ∂J_j/∂q_i = [ω_i × ω_j ; ω_i × v_j]    for i ≤ j  (joint i moves axis j and point P),
        ∂J_j/∂q_i = [0         ; ω_j × v_i]    for i > j  (joint i moves only P, at rate v_i).

    Pitfall: valid only if the columns are in root-to-tip order along one chain to P and the
    measured-in frame A does not move with these joints; ``ChainKinematics`` checks both.
    Vectorized: ~10 µs for n = 7.

    Args:
        J: The 6 × n spatial Jacobian [ω; v], columns root to tip.

    Returns:
        H of shape (n, 6, n) with H[i] = ∂J/∂q_i, in the units of J per radian (the angular rows
        in 1/rad, the linear rows in m/rad²; per metre for prismatic joints).
    """
    n = J.shape[1]
    S = (_SKEW @ J[:3]).T.reshape(n, 3, 3)  # S[i] = [ω_i]×
    # T[i, :, j] = [ω_i × ω_j; ω_i × v_j] for every pair (i, j).
    T = np.matmul(S[:, None], J.reshape(2, 3, n)[None]).reshape(n, 6, n)
    upper, lower = _triangle_masks(n)
    H = T * upper
    H[:, 3:, :] += T[:, 3:, :].transpose(2, 1, 0) * lower  # [i, :, j] ← ω_j × v_i for i > j
    return H
