"""φ_pos, operational-space position control of points (Craig, paper ref [20]; Sec. V-C-1).

Each target drives a point P fixed in a frame E toward a reference position p_WT (and optionally
E's orientation toward R_WT): the task rows are J = [J_ω; J_v] of P over the 16 commanded joints
and e = [k_r·θ·a; k_p·(p_WT − p_WP)], θ·a the angle-axis of R_WT·R_WEᵀ, with the linear rate
clipped to `max_speed` so that far targets are approached at a bounded speed.

The references arrive on the abstract input port ``reference``: a list of `RigidTransform` X_WT,
one per target (the source is pluggable: constants, the stereo estimate of the box, a planner).

A relative target (``PointTarget(relative_to=B)``) drives P's pose in a frame B instead of the
world: the error is p_BT − p_BP (and θ·a of R_BT·R_BEᵀ), its reference X_BT, and its rows are
Drake's J of E's spatial velocity measured in B and expressed in B
(`CalcJacobianSpatialVelocity(..., frame_A=B, frame_E=B)`, [J_ω; J_v]: both frames' joints
act, e.g. two hands held a fixed distance apart).

Rows in one level share units after scaling: `length` L (m/rad) multiplies the orientation rows
(L·J_ω, L·k_r·θ·a, in m/s) so that the composer's relative damping and any least-squares compromise
weigh a radian of turn as L metres of travel (a 6-D frame task, `pose` in a law). The default
L = 1 leaves the rows as they were.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable

from dexter_drake.control.errors import ControlError
from dexter_drake.control.primitives.primitive import Primitive, Task


@dataclass(frozen=True)
class PointTarget:
    """A point P fixed in `frame` (E) at p_EP, to bring to a reference position (and rotation).

    Attributes:
        frame: E, e.g. a hand's grasp point frame.
        p_EP: P's position in E, m.
        orientation: Also track the reference's rotation (three more task rows).
        relative_to: B: drive P's pose in B (reference X_BT); None: the world.
    """

    frame: Frame  # E, e.g. a hand's grasp point frame
    p_EP: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: bool = False  # also track the reference's rotation
    relative_to: Frame | None = None  # B: drive P's pose in B (reference X_BT); None: the world


def orientation_error(R_WT: RotationMatrix, R_WE: RotationMatrix) -> np.ndarray:
    """θ·a with R_WT = Rot(a, θ)·R_WE: the rotation that takes E onto T.

    Args:
        R_WT: The reference rotation T in W.
        R_WE: The frame E's rotation in W.

    Returns:
        θ·a (3,), rad, expressed in W.
    """
    aa = (R_WT @ R_WE.inverse()).ToAngleAxis()
    return aa.angle() * aa.axis()


class PositionController(Primitive):
    """φ_pos for one or several points (bimanual reach: both hands at once).

    .. pydrake_system::

        name: PositionController
        input_ports:
        - state
        - reference
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``reference`` (input): abstract, a list of `RigidTransform`, one X_WT (or X_BT) per
          target.
        - ``jacobian`` (output): abstract, a (3 or 6 per target) × n ndarray, [L·J_ω; J_v] per target (n the
          commanded joints).
        - ``error`` (output): abstract, an ndarray, [L·k_r·θ·a; the clipped k_p·(p_WT − p_WP)] per target,
          m/s.
        - ``value`` (output): vector of 1, the largest distance of a point from its reference, m.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names), the columns of
            every J.
        targets: The points to drive, one reference each.
        kp: k_p, the position gain, 1/s.
        kr: k_r, the orientation gain, 1/s.
        max_speed: The linear rate's bound per target, m/s.
        name: The system's name; default a unique name from `default_name`.
        length: L, the length that weighs a radian of turn as L metres (m/rad, > 0; module
            docstring).

    Raises:
        ControlError: `length` not positive and finite, no target, or a bad joint
            (`CommandedJoints.of`).
    """

    default_name = "pos"

    def __init__(self, plant: MultibodyPlant, joints, targets: list[PointTarget], *, kp: float = 4.0,
                 kr: float = 1.5, max_speed: float = 0.25, name: str | None = None, length: float = 1.0):
        super().__init__(plant, joints, name=name)
        if not (length > 0 and math.isfinite(length)):
            raise ControlError(f"φ_pos: the orientation rows' length must be positive, got {length}")
        self.length = float(length)
        self.targets = list(targets)
        if not self.targets:
            raise ControlError("φ_pos needs at least one target")
        self.frames = [t.frame for t in self.targets]
        self.kp, self.kr, self.max_speed = kp, kr, max_speed
        # Per target, fixed for the primitive's life: p_EP as an array, and whether P is E's
        # origin (then p_WP is X_WE's translation, exactly: R·0 + p = p, with no pybind call).
        self._world = plant.world_frame()
        self._points = [(frame, np.array(t.p_EP, dtype=float), not any(t.p_EP), t.orientation,
                         self._world if t.relative_to is None else t.relative_to)
                        for t, frame in zip(self.targets, self.frames, strict=True)]
        default = [RigidTransform() for _ in self.targets]
        self._reference_port = self.DeclareAbstractInputPort(
            "reference", AbstractValue.Make(default))
        self._reference: list[RigidTransform] = default

    @property
    def task_rows(self) -> int:
        """Three rows per target, six for a target with an orientation."""
        return sum(6 if t.orientation else 3 for t in self.targets)

    def set_references(self, references: list[RigidTransform]) -> None:
        """The references X_WT for `compute_task` called directly.

        Outside a diagram; inside one the ``reference`` port is read instead.

        Args:
            references: One `RigidTransform` per target, X_WT (or X_BT for a relative target).

        Raises:
            ControlError: Not one reference per target.
        """
        if len(references) != len(self.targets):
            raise ControlError(f"{self.get_name()}: {len(references)} references for "
                             f"{len(self.targets)} targets")
        self._reference = list(references)

    def prepare(self, context) -> None:
        """Read the ``reference`` input for `compute_task`.

        Args:
            context: This system's context.

        Raises:
            ControlError: The reference does not hold one pose per target.
        """
        self._reference = self._evaluated_reference  # read by `_extra_key` just before
        if len(self._reference) != len(self.targets):
            raise ControlError(f"{self.get_name()}: reference has {len(self._reference)} poses for "
                             f"{len(self.targets)} targets")

    def _extra_key(self, context) -> bytes:
        self._evaluated_reference = references = self._reference_port.Eval(context)
        return b"".join([X.GetAsMatrix34().tobytes() for X in references])

    def point_positions(self, plant_context) -> list[np.ndarray]:
        """Each point's position in its target's frame (the world's, or B's for a relative one).

        Args:
            plant_context: A plant context at the configuration.

        Returns:
            One p_WP (or p_BP) (3,) per target, m.
        """
        return [self.plant.CalcPointsPositions(plant_context, frame, p_EP[:, None], B)[:, 0]
                for frame, p_EP, _, _, B in self._points]

    def compute_value(self, plant_context) -> float:
        """The largest distance of a point from its reference: `compute_task`'s value, without the
        Jacobians (φ_pos is logged at every tick of the laws that do not use it).

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The distance, m.
        """
        distance = 0.0
        for (frame, p_EP, at_origin, _, W), X_WT in zip(self._points, self._reference, strict=True):
            X_WE = self.plant.CalcRelativeTransform(plant_context, W, frame)
            dp = X_WT.translation() - (X_WE.translation() if at_origin else X_WE @ p_EP)
            distance = max(distance, math.sqrt(dp.dot(dp)))
        return distance

    def compute_task(self, plant_context) -> Task:
        """The task at `plant_context`: per target [L·J_ω; J_v] and [L·k_r·θ·a; k_p·dp clipped to max_speed].

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is the largest distance of a point from its reference, m.
        """
        rows, errors, distance = [], [], 0.0
        # W below is the frame each target is measured and expressed in: the world, or B.
        for (frame, p_EP, at_origin, orientation, W), X_WT in zip(self._points, self._reference,
                                                                 strict=True):
            J = self.commanded_columns(self.plant.CalcJacobianSpatialVelocity(
                plant_context, JacobianWrtVariable.kV, frame, p_EP, W, W))
            X_WE = self.plant.CalcRelativeTransform(plant_context, W, frame)
            p_WP = X_WE.translation() if at_origin else X_WE @ p_EP
            dp = X_WT.translation() - p_WP
            distance = max(distance, math.sqrt(dp.dot(dp)))  # ‖dp‖, as np.linalg.norm computes it
            v = self.kp * dp
            speed = math.sqrt(v.dot(v))
            if speed > self.max_speed:
                v *= self.max_speed / speed
            if orientation:
                rotation_rate = self.kr * orientation_error(X_WT.rotation(), X_WE.rotation())
                if self.length == 1.0:
                    rows.append(J[:3])
                    errors.append(rotation_rate)
                else:
                    rows.append(self.length * J[:3])
                    errors.append(self.length * rotation_rate)
            rows.append(J[3:])
            errors.append(v)
        return Task(np.concatenate(rows), np.concatenate(errors), value=distance)
