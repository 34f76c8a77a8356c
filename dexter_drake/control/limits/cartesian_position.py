"""`CartesianPositionLimit`: a frame's origin kept in a box or half-spaces, as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import Context

from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import _check_period_and_gain, _StateLimit


class CartesianPositionLimit(_StateLimit):
    """A frame's origin kept in half-spaces nᵢᵀ p_WF ≤ bᵢ (world frame; module docstring).

    Give `lower`/`upper` (3 values each, m, ±inf for none: an axis-aligned box) or `normals`
    (k × 3) with `offsets` (k); `point` (p_FP, m) moves the limited point off the frame's origin.

    .. pydrake_system::

        name: CartesianPositionLimit
        input_ports:
        - state
        output_ports:
        - bounds
    """

    def __init__(self, plant: MultibodyPlant, joints, frame, period: float, lower=None, upper=None,
                 normals=None, offsets=None, point=None, gain: float = 1.0,
                 name: str | None = None):
        super().__init__(plant, joints, name or f"cartesian_limit[{frame.name()}]")
        _check_period_and_gain(period, gain)
        self.frame, self.period, self.gain = frame, period, gain
        self.p_FP = np.zeros(3) if point is None else np.asarray(point, float).reshape(3)
        rows, offs = [], []
        if lower is not None or upper is not None:
            lo = np.full(3, -np.inf) if lower is None else np.asarray(lower, float).reshape(3)
            hi = np.full(3, np.inf) if upper is None else np.asarray(upper, float).reshape(3)
            if np.any(lo > hi):
                raise ValueError(f"box lower {lo} exceeds upper {hi}")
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
                raise ValueError("normals must be k × 3 with k offsets")
            rows.extend(N)
            offs.extend(b)
        if not rows:
            raise ValueError("a Cartesian limit needs a box (lower/upper) or half-spaces (normals, offsets)")
        self.normals, self.offsets = np.array(rows), np.array(offs)
        if not (np.all(np.isfinite(self.normals)) and np.all(np.isfinite(self.offsets))):
            raise ValueError("half-space normals and offsets must be finite")

    def position(self, plant_context: Context) -> np.ndarray:
        """p_WP, the limited point in the world (m)."""
        return self.plant.CalcPointsPositions(plant_context, self.frame, self.p_FP[:, None],
                                              self.plant.world_frame())[:, 0]

    def compute_bounds(self, context: Context) -> Bounds:
        plant_context = self.scratch.set_state(self._state_port.Eval(context))
        world = self.plant.world_frame()
        J = self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self.frame, self.p_FP, world, world)[:, self.joints.v]
        slack = self.offsets - self.normals @ self.position(plant_context)
        upper = self.gain * slack / self.period
        return Bounds(self.normals @ J, np.full(len(upper), -np.inf), upper)
