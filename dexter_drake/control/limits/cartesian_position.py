"""`CartesianPositionLimit`: a frame's origin kept in a box or half-spaces, as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import Context

from dexter_drake.control.errors import ControlError
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import _check_period_and_gain, _StateLimit


class CartesianPositionLimit(_StateLimit):
    """A frame's origin kept in half-spaces nᵢᵀ p_WF ≤ bᵢ (world frame; module docstring).

    Give `lower`/`upper` (an axis-aligned box) or `normals` with `offsets`, or both.

    .. pydrake_system::

        name: CartesianPositionLimit
        input_ports:
        - state
        output_ports:
        - bounds

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``bounds`` (output): abstract, a `Bounds` over the n commanded joints. One row per half-space.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (names, Joint objects or a `CommandedJoints`), the columns of
            the bounds.
        frame: The limited frame F.
        period: T, the control period over which q̇ is held, s (> 0).
        lower: The box's lower corner in W (3,), m, −inf for none.
        upper: The box's upper corner in W (3,), m, +inf for none.
        normals: Half-space normals nᵢ in W (k × 3).
        offsets: Half-space offsets bᵢ (k,), m.
        point: p_FP, the limited point in F (3,), m; default F's origin.
        gain: The fraction of the remaining slack one step may use, in (0, 1]; 1 reaches the limit.
        name: The system's name; default ``cartesian_limit[<frame>]``.

    Raises:
        ControlError: `period` not positive or `gain` outside (0, 1]; the box's lower corner exceeds its
            upper; `normals` not k × 3 with k `offsets`; neither a box nor half-spaces; a
            non-finite normal or offset; or a bad joint (`CommandedJoints.of`).
    """

    def __init__(self, plant: MultibodyPlant, joints, frame, period: float, *, lower=None, upper=None,
                 normals=None, offsets=None, point=None, gain: float = 1.0,
                 name: str | None = None):
        super().__init__(plant, joints, name=name or f"cartesian_limit[{frame.name()}]")
        _check_period_and_gain(period, gain)
        self.frame, self.period, self.gain = frame, period, gain
        self.p_FP = np.zeros(3) if point is None else np.asarray(point, float).reshape(3)
        rows, offs = [], []
        if lower is not None or upper is not None:
            lo = np.full(3, -np.inf) if lower is None else np.asarray(lower, float).reshape(3)
            hi = np.full(3, np.inf) if upper is None else np.asarray(upper, float).reshape(3)
            if np.any(lo > hi):
                raise ControlError(f"box lower {lo} exceeds upper {hi}")
            for i in range(3):
                if np.isfinite(hi[i]):
                    rows.append(np.eye(3)[i])
                    offs.append(hi[i])
                if np.isfinite(lo[i]):
                    rows.append(-np.eye(3)[i])
                    offs.append(-lo[i])
        if normals is not None:
            N = np.atleast_2d(np.asarray(normals, float))
            b = np.asarray(offsets, float).reshape(-1)
            if N.shape[1] != 3 or b.shape != (N.shape[0],):
                raise ControlError("normals must be k × 3 with k offsets")
            rows.extend(N)
            offs.extend(b)
        if not rows:
            raise ControlError("a Cartesian limit needs a box (lower/upper) or half-spaces "
                               "(normals, offsets)")
        self.normals, self.offsets = np.array(rows), np.array(offs)
        if not (np.all(np.isfinite(self.normals)) and np.all(np.isfinite(self.offsets))):
            raise ControlError("half-space normals and offsets must be finite")

    def position(self, plant_context: Context) -> np.ndarray:
        """p_WP, the limited point in the world.

        Args:
            plant_context: A plant context at the configuration.

        Returns:
            p_WP (3,), m.
        """
        return self.plant.CalcPointsPositions(plant_context, self.frame, self.p_FP[:, None],
                                              self.plant.world_frame())[:, 0]

    def compute_bounds(self, context: Context) -> Bounds:
        """Args:
            context: This system's context.

        Returns:
            The bounds on q̇ for this context.
        """
        plant_context = self.scratch.set_state(self._state_port.Eval(context))
        world = self.plant.world_frame()
        J = self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self.frame, self.p_FP, world, world)[:, self.joints.v]
        slack = self.offsets - self.normals @ self.position(plant_context)
        upper = self.gain * slack / self.period
        return Bounds(self.normals @ J, np.full(len(upper), -np.inf), upper)
