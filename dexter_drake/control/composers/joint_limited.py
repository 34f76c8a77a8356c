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

Speed limits are treated the same way for the most superior level (saturation in the nullspace,
Flacco, De Luca & Khatib 2012): where that level alone would exceed v_max, the joints that bind it
are held at ±v_max — their motion moved to every task's right-hand side — and the stack is solved
again over the other joints. A slow joint (PR2's torso lift, 13 mm/s) then no longer scales the
whole arm's command down to its own speed; the others make up the rest. Without it the
priority-respecting saturation of `prioritized_solve` keeps the direction of the level's command
and slows every joint alike.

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
from dexter_drake.control.composers.prioritized import (
    PrioritizedResult,
    level_dampings,
    prioritized_solve,
)


@dataclass(frozen=True)
class ClampedResult:
    """A `PrioritizedResult` with the joints held at a limit at this tick (boolean, n)."""

    result: PrioritizedResult
    clamped: np.ndarray

    @property
    def velocity(self) -> np.ndarray:
        return self.result.velocity


def _settled(masked, result: PrioritizedResult, v_max, damping, lm_damping) -> PrioritizedResult:
    """The command with the subordinate levels scaled by s (module docstring)."""
    if len(masked) < 2:
        return result
    J0, e0 = np.atleast_2d(masked[0][0]), np.atleast_1d(masked[0][1])
    first = lambda value: value[0] if np.ndim(value) else value  # noqa: E731
    top = prioritized_solve(masked[:1], v_max, first(damping), lm_damping=first(lm_damping)).velocity
    ee = float(e0 @ e0)
    s = 1.0 if ee == 0.0 else min(1.0, max(0.0, float(e0 @ (J0 @ top)) / ee))
    if s >= 1.0 - 1e-12:  # level 0 met (to rounding): the plain stack's command, bit for bit
        return result
    return PrioritizedResult(top + s * (result.velocity - top), result.residuals, result.ranks,
                             result.saturation)


def limit_clamped_solve(tasks, q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, period: float,
                        v_max=None, damping=None, settle: bool = False,
                        lm_damping=None) -> ClampedResult:
    """`prioritized_solve` over the joints whose next position stays in [q_min, q_max].

    q: the commanded joints' positions (rad or m); q_min, q_max: their limits, ±inf for none (such
    a joint is never clamped); period T (s): the step q → q + T·q̇ the command is held for.
    settle: damp the subordinate levels by the most superior level's achieved fraction
    (module docstring); the result's residuals are then the plain stack's. v_max: the joints'
    speed limits; the most superior level's binding joints are held at them (module docstring).
    damping, lm_damping:
    `prioritized_solve`'s (None: each level's own).
    """
    if damping is None or lm_damping is None:
        own_damping, own_lm = level_dampings([J for J, _ in tasks])
        damping = own_damping if damping is None else damping
        lm_damping = own_lm if lm_damping is None else lm_damping
    n = len(q)
    free = np.ones(n, dtype=bool)
    held = np.zeros(n)  # the velocity of a joint held at its speed limit (0 for the others)
    if v_max is None or (type(v_max) is np.ndarray and v_max.shape == (n,)):
        limit = v_max
    else:
        limit = np.broadcast_to(np.asarray(v_max, dtype=float), (n,))
    first = lambda value: value[0] if np.ndim(value) else value  # noqa: E731
    masked = tasks
    while True:
        result = prioritized_solve(masked, limit, damping, lm_damping=lm_damping)
        if limit is not None and result.saturation < 1.0 - 1e-12:
            # The most superior level alone beyond the speed limits: hold the joints that bind it
            # at their limit and solve again over the others (module docstring). (Unsaturated,
            # the stack's first level is that level alone, which then fits.)
            top = result if len(masked) == 1 else prioritized_solve(
                masked[:1], limit, first(damping), lm_damping=first(lm_damping))
            if top.saturation < 1.0 - 1e-12:
                binding = free & (np.abs(top.velocity) >= limit * (1 - 1e-9)) & np.isfinite(limit)
                if binding.any() and not binding.all():
                    held[binding] = np.sign(top.velocity[binding]) * limit[binding]
                    free &= ~binding
                    masked = _masked(tasks, free, held)
                    continue
        if settle:
            result = _settled(masked, result, limit, damping, lm_damping)
        velocity = result.velocity + held
        q_next = q + period * velocity
        leaving = (q_next < q_min) | (q_next > q_max)
        if leaving.any():
            leaving &= free | (held != 0)
        if not leaving.any():
            if masked is not tasks:
                result = PrioritizedResult(velocity, result.residuals, result.ranks, result.saturation)
            return ClampedResult(result, ~free)
        free &= ~leaving
        held[leaving] = 0.0
        masked = _masked(tasks, free, held)


def _masked(tasks, free: np.ndarray, held: np.ndarray) -> list:
    """The tasks over the free joints, the held joints' motion moved to their right-hand sides."""
    return [(np.atleast_2d(J) * free, e - np.atleast_2d(J) @ held) for J, e in tasks]


class JointLimitedComposer(NullspaceComposer):
    """A `NullspaceComposer` that clamps joints at their position limits (module docstring).

    Extra input ``positions`` (n): the commanded joints' positions, in column order; extra output
    ``clamped`` (n): 1 for a joint held at a limit at this tick. q_min, q_max: the limits (n);
    period: the control period T (s). settle: damp the subordinate levels where the most
    superior task cannot be met (module docstring).

    Ports:
        - ``jacobian_0`` (input): abstract, the m_k × n ndarray J_k of level k (0 the most
          superior), one per level, ``jacobian_{L-1}`` the last.
        - ``error_0`` (input): abstract, the m_k ndarray e_k of level k, one per level.
        - ``positions`` (input): vector of n, the commanded joints' positions q.
        - ``velocity`` (output): vector of n, the commanded joint velocity q̇ (rad/s, m/s).
        - ``diagnostics`` (output): abstract, the `PrioritizedResult` of the solve.
        - ``clamped`` (output): vector of n, 1 for each joint held at a limit, else 0.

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
                 v_max=None, damping=None, level_names=None, settle: bool = False,
                 lm_damping=None):
        super().__init__(num_joints, num_levels, v_max, damping, level_names, lm_damping)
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
                                                 self.v_max, self.damping, self.settle,
                                                 self.lm_damping)
            except ValueError as e:
                raise ValueError(f"{e} (levels, most superior first: {self.level_names})") from None
            self._memo_key = key
        return self._memo

    def _calc_diagnostics(self, context, output) -> None:
        output.set_value(self.solve(context).result)

    def _calc_clamped(self, context, output) -> None:
        output.SetFromVector(self.solve(context).clamped.astype(float))
