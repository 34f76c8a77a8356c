"""Strict priority that stops at the joints' position limits (clamping, then re-solving).

φ_rom keeps the joints near the middle of their ranges only in the nullspace of the superior
tasks, so a superior reach toward a far target can still drive a joint into its limit. A real
joint stops there. `JointLimitedComposer` makes the command respect that, the way
task-priority inverse kinematics with joint-limit clamping does (Baerlocher & Boulic, "An inverse
kinematics architecture enforcing an arbitrary number of strict priority levels", 2004): solve the
whole stack; every joint whose next position q + T·q̇ (T the control period) would leave
[q_min, q_max] is clamped — its column removed from every task, its velocity zero — and the
stack is solved again over the free joints, until no free joint leaves its range. The superior
tasks then get from the remaining joints what they still can, in the same strict priority; a
joint moving back into its range is free again at the next tick. An infinite limit (a continuous
revolute joint, an unbounded prismatic one) never clamps: no finite q + T·q̇ leaves (−∞, ∞).

With ``settle=True`` the subordinate levels are damped by how much of its desired rate the most
superior task gets. With δ_0 the most superior level's own solution (over the free joints) and
q̇_full the whole stack's,

    q̇ = δ_0 + s·(q̇_full − δ_0),    s = clip(e_0ᵀ J_0 δ_0 / ‖e_0‖², 0, 1)

(s = 1 whenever level 0 is met, J_0 δ_0 = e_0, so the command is then the plain stack's). At a
target the most superior task cannot reach (an arm stretched toward it, its error along the
singular direction) s → 0: the subordinates stop with it, instead of turning in its nullspace
against its damped inverse, which at a control period of 10 ms reverses the joint velocity every
tick. Every subordinate contribution lies in the nullspace of level 0, so the scaling never
disturbs it, and all subordinates are scaled alike (their priority among themselves is kept).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexter_drake.control.composers.nullspace import NullspaceComposer
from dexter_drake.control.composers.prioritized import PrioritizedResult, prioritized_solve


@dataclass(frozen=True)
class ClampedResult:
    """A `PrioritizedResult` with the joints held at a limit at this tick (boolean, n)."""

    result: PrioritizedResult
    clamped: np.ndarray

    @property
    def velocity(self) -> np.ndarray:
        return self.result.velocity


def _settled(masked, result: PrioritizedResult, v_max, damping) -> PrioritizedResult:
    """The command with the subordinate levels scaled by s (module docstring)."""
    if len(masked) < 2:
        return result
    J0, e0 = np.atleast_2d(masked[0][0]), np.atleast_1d(masked[0][1])
    first_damping = damping[0] if np.ndim(damping) else damping
    top = prioritized_solve(masked[:1], v_max, first_damping).velocity
    ee = float(e0 @ e0)
    s = 1.0 if ee == 0.0 else min(1.0, max(0.0, float(e0 @ (J0 @ top)) / ee))
    if s >= 1.0 - 1e-12:  # level 0 met (to rounding): the plain stack's command, bit for bit
        return result
    return PrioritizedResult(top + s * (result.velocity - top), result.residuals, result.ranks,
                             result.saturation)


def limit_clamped_solve(tasks, q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, period: float,
                        v_max=None, damping=1e-3, settle: bool = False) -> ClampedResult:
    """`prioritized_solve` over the joints whose next position stays in [q_min, q_max].

    q: the commanded joints' positions (rad or m); q_min, q_max: their limits, ±inf for none (such
    a joint is never clamped); period T (s): the step q → q + T·q̇ the command is held for.
    settle: damp the subordinate levels by the most superior level's achieved fraction
    (module docstring); the result's residuals are then the plain stack's.
    """
    n = len(q)
    free = np.ones(n, dtype=bool)
    while True:
        masked = tasks if free.all() else [(np.atleast_2d(J) * free, e) for J, e in tasks]
        result = prioritized_solve(masked, v_max, damping)
        if settle:
            result = _settled(masked, result, v_max, damping)
        q_next = q + period * result.velocity
        leaving = free & ((q_next < q_min) | (q_next > q_max))
        if not leaving.any():
            return ClampedResult(result, ~free)
        free &= ~leaving


class JointLimitedComposer(NullspaceComposer):
    """A `NullspaceComposer` that clamps joints at their position limits (module docstring).

    Extra input ``positions`` (n): the commanded joints' positions, in column order; extra output
    ``clamped`` (n): 1 for a joint held at a limit at this tick. q_min, q_max: the limits (n);
    period: the control period T (s). settle: damp the subordinate levels where the most
    superior task cannot be met (module docstring).

    .. pydrake_system::

        name: JointLimitedComposer
        input_ports:
        - jacobian_0
        - error_0
        - ...
        - jacobian_{L-1}
        - error_{L-1}
        - positions
        output_ports:
        - velocity
        - diagnostics
        - clamped
    """

    def __init__(self, num_joints: int, num_levels: int, q_min, q_max, period: float,
                 v_max=None, damping=1e-3, level_names=None, settle: bool = False):
        super().__init__(num_joints, num_levels, v_max, damping, level_names)
        self.settle = settle
        self.set_name("joint_limited_composer")
        self.q_min, self.q_max = np.asarray(q_min, float), np.asarray(q_max, float)
        if self.q_min.shape != (num_joints,) or self.q_max.shape != (num_joints,):
            raise ValueError(f"need {num_joints} lower and upper limits")
        self.period = period
        self._positions_port = self.DeclareVectorInputPort("positions", num_joints)
        self.DeclareVectorOutputPort("clamped", num_joints, self._calc_clamped)

    def solve(self, context) -> ClampedResult:
        tasks = self.tasks(context)
        q = self._positions_port.Eval(context)
        key = q.tobytes() + b"".join(J.tobytes() + e.tobytes() for J, e in tasks)
        if key != self._memo_key:
            try:
                self._memo = limit_clamped_solve(tasks, q, self.q_min, self.q_max, self.period,
                                                 self.v_max, self.damping, self.settle)
            except ValueError as e:
                raise ValueError(f"{e} (levels, most superior first: {self.level_names})") from None
            self._memo_key = key
        return self._memo

    def _calc_diagnostics(self, context, output) -> None:
        output.set_value(self.solve(context).result)

    def _calc_clamped(self, context, output) -> None:
        output.SetFromVector(self.solve(context).clamped.astype(float))
