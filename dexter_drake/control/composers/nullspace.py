"""The `NullspaceComposer`: the paper's "subject-to" operator ◁ as a LeafSystem.

Inputs: for each level k = 0 … K−1, MOST SUPERIOR FIRST, ``jacobian_k`` and ``error_k`` (the
abstract ports every `Primitive` publishes). Outputs: ``velocity`` (n, the joint-velocity command,
saturated to the joint velocity limits with its direction kept) and ``diagnostics`` (a
`PrioritizedResult`: per-level residual and rank, the saturation factor). The math is
`dexter_drake.control.prioritized.prioritized_solve` (recursive augmented-
Jacobian nullspace, exact projector, damped inversion).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from dexter_drake.control.composers.prioritized import PrioritizedResult, prioritized_solve


class NullspaceComposer(LeafSystem):
    """Strict-priority composition of `num_levels` (jacobian, error) pairs into a joint velocity.

    Level 0 is the most superior. ``jacobian_k`` (an m_k × `num_joints` array) and ``error_k``
    (m_k) are level k's task, as a `Primitive` publishes it; ``velocity`` is the commanded joint
    velocity q̇ (`prioritized_solve`: each level solved in the nullspace of all levels above it,
    saturated at `v_max` without disturbing a superior level); ``diagnostics`` is the solve's
    `PrioritizedResult`.

    damping: each level's singularity-robust damping, or one for all; None (the default): each
    level's own, as its `Primitive` publishes it with its Jacobian (1 for a potential field, a
    small one for a task; `TASK_DAMPING` for a Jacobian that carries none). lm_damping: each
    level's error-scaled damping λ_k (`prioritized_solve`), or one for all; None: each level's own
    (0 where none is published).

    Ports:
        - ``jacobian_0`` (input): abstract, the m_k × n ndarray J_k of level k (0 the most
          superior), one per level, ``jacobian_{L-1}`` the last.
        - ``error_0`` (input): abstract, the m_k ndarray e_k of level k, one per level.
        - ``velocity`` (output): vector of n, the commanded joint velocity q̇ (rad/s, m/s).
        - ``diagnostics`` (output): abstract, the `PrioritizedResult` of the solve.

    .. pydrake_system::

        name: NullspaceComposer
        input_ports:
        - jacobian_0
        - error_0
        - ...
        - jacobian_{L-1}
        - error_{L-1}
        output_ports:
        - velocity
        - diagnostics
    """

    def __init__(self, num_joints: int, num_levels: int, v_max: float | np.ndarray | None = None,
                 damping: float | list[float] | None = None, level_names: list[str] | None = None,
                 lm_damping: float | list[float] | None = None):
        super().__init__()
        if num_levels < 1:
            raise ValueError("a NullspaceComposer needs at least one level")
        self.set_name("nullspace_composer")
        self.num_joints = num_joints
        self.v_max = v_max
        self.damping = damping
        self.lm_damping = lm_damping
        self.level_names = level_names or [str(k) for k in range(num_levels)]
        self._jacobian_ports = []
        self._error_ports = []
        for k in range(num_levels):
            self._jacobian_ports.append(self.DeclareAbstractInputPort(
                f"jacobian_{k}", AbstractValue.Make(np.zeros((0, num_joints)))))
            self._error_ports.append(self.DeclareAbstractInputPort(
                f"error_{k}", AbstractValue.Make(np.zeros(0))))
        self.DeclareVectorOutputPort("velocity", num_joints, self._calc_velocity)
        self.DeclareAbstractOutputPort(
            "diagnostics",
            lambda: AbstractValue.Make(PrioritizedResult(np.zeros(num_joints), np.zeros(0),
                                                         np.zeros(0, dtype=int), 1.0)),
            self._calc_diagnostics,
        )
        self._memo_key = None
        self._memo = None
        # Where the joint velocity is taken from: this `velocity` port, or the zero-order hold
        # `add_law(..., period=T)` puts after it (then also `hold`).
        self.velocity_output = self.GetOutputPort("velocity")
        self.hold = None

    def tasks(self, context) -> list[tuple[np.ndarray, np.ndarray]]:
        return [(J.Eval(context), e.Eval(context))
                for J, e in zip(self._jacobian_ports, self._error_ports, strict=True)]

    def solve(self, context) -> PrioritizedResult:
        tasks = self.tasks(context)
        key = b"".join(J.tobytes() + e.tobytes() for J, e in tasks)
        if key != self._memo_key:
            try:
                self._memo = prioritized_solve(tasks, self.v_max, self.damping,
                                               lm_damping=self.lm_damping)
            except ValueError as e:
                raise ValueError(f"{e} (levels, most superior first: {self.level_names})") from None
            self._memo_key = key
        return self._memo

    def _calc_velocity(self, context, output) -> None:
        output.SetFromVector(self.solve(context).velocity)

    def _calc_diagnostics(self, context, output) -> None:
        output.set_value(self.solve(context))
