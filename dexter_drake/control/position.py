"""φ_pos, operational-space position control of points (Craig, paper ref [20]; Sec. V-C-1).

Each target drives a point P fixed in a frame E toward a reference position p_WT (and optionally
E's orientation toward R_WT): the task rows are J = [J_ω; J_v] of P over the 16 commanded joints
and e = [k_r·θ·a; k_p·(p_WT − p_WP)], θ·a the angle-axis of R_WT·R_WEᵀ, with the linear rate
clipped to `max_speed` so that far targets are approached at a bounded speed.

The references arrive on the abstract input port ``reference``: a list of `RigidTransform` X_WT,
one per target (the source is pluggable: constants, the stereo estimate of the box, a planner).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable

from dexter_drake.control.primitive import Primitive, Task


@dataclass(frozen=True)
class PointTarget:
    """A point P fixed in `frame` (E) at p_EP, to bring to a reference position (and rotation)."""

    frame: Frame  # E, e.g. a hand's grasp point frame
    p_EP: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: bool = False  # also track the reference's rotation


def orientation_error(R_WT: RotationMatrix, R_WE: RotationMatrix) -> np.ndarray:
    """θ·a (3, in W) with R_WT = Rot(a, θ)·R_WE: the rotation that takes E onto T."""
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
    """

    def __init__(self, plant: MultibodyPlant, joints, targets: list[PointTarget], kp: float = 4.0,
                 kr: float = 1.5, max_speed: float = 0.25, name: str = "pos"):
        super().__init__(plant, joints, name)
        self.targets = list(targets)
        if not self.targets:
            raise ValueError("φ_pos needs at least one target")
        self.frames = [t.frame for t in self.targets]
        self.kp, self.kr, self.max_speed = kp, kr, max_speed
        # Per target, fixed for the primitive's life: p_EP as an array, and whether P is E's
        # origin (then p_WP is X_WE's translation, exactly: R·0 + p = p, with no pybind call).
        self._points = [(frame, np.array(t.p_EP, dtype=float), not any(t.p_EP), t.orientation)
                        for t, frame in zip(self.targets, self.frames, strict=True)]
        self._world = plant.world_frame()
        default = [RigidTransform() for _ in self.targets]
        self._reference_port = self.DeclareAbstractInputPort(
            "reference", AbstractValue.Make(default))
        self._reference: list[RigidTransform] = default

    def set_references(self, references: list[RigidTransform]) -> None:
        """The references X_WT for `compute_task` called directly (outside a diagram, where the
        ``reference`` port is read instead)."""
        if len(references) != len(self.targets):
            raise ValueError(f"{self.get_name()}: {len(references)} references for "
                             f"{len(self.targets)} targets")
        self._reference = list(references)

    def prepare(self, context) -> None:
        self._reference = self._evaluated_reference  # read by `_extra_key` just before
        if len(self._reference) != len(self.targets):
            raise ValueError(f"{self.get_name()}: reference has {len(self._reference)} poses for "
                             f"{len(self.targets)} targets")

    def _extra_key(self, context) -> bytes:
        self._evaluated_reference = references = self._reference_port.Eval(context)
        return b"".join([X.GetAsMatrix34().tobytes() for X in references])

    def point_positions(self, plant_context) -> list[np.ndarray]:
        W = self.plant.world_frame()
        return [self.plant.CalcPointsPositions(plant_context, frame, np.array(t.p_EP)[:, None],
                                               W)[:, 0]
                for t, frame in zip(self.targets, self.frames, strict=True)]

    def compute_value(self, plant_context) -> float:
        """The largest distance of a point from its reference: `compute_task`'s value, without
        the Jacobians (φ_pos is logged at every tick of the laws that do not use it)."""
        W = self._world
        distance = 0.0
        for (frame, p_EP, at_origin, _), X_WT in zip(self._points, self._reference, strict=True):
            X_WE = self.plant.CalcRelativeTransform(plant_context, W, frame)
            dp = X_WT.translation() - (X_WE.translation() if at_origin else X_WE @ p_EP)
            distance = max(distance, math.sqrt(dp.dot(dp)))
        return distance

    def compute_task(self, plant_context) -> Task:
        W = self._world
        columns = self.joints.v
        rows, errors, distance = [], [], 0.0
        for (frame, p_EP, at_origin, orientation), X_WT in zip(self._points, self._reference,
                                                              strict=True):
            J = self.plant.CalcJacobianSpatialVelocity(
                plant_context, JacobianWrtVariable.kV, frame, p_EP, W, W)[:, columns]
            X_WE = self.plant.CalcRelativeTransform(plant_context, W, frame)
            p_WP = X_WE.translation() if at_origin else X_WE @ p_EP
            dp = X_WT.translation() - p_WP
            distance = max(distance, math.sqrt(dp.dot(dp)))  # ‖dp‖, as np.linalg.norm computes it
            v = self.kp * dp
            speed = math.sqrt(v.dot(v))
            if speed > self.max_speed:
                v *= self.max_speed / speed
            if orientation:
                rows.append(J[:3])
                errors.append(self.kr * orientation_error(X_WT.rotation(), X_WE.rotation()))
            rows.append(J[3:])
            errors.append(v)
        return Task(np.concatenate(rows), np.concatenate(errors), value=distance)
