"""The `HierarchicalQPComposer`: the subject-to operator ◁ over tasks and limits, as a LeafSystem.

Where `NullspaceComposer` composes (Jacobian, error) tasks only, this composer also takes
inequality levels (`Bounds` from a `Limit`: joint position, velocity and acceleration limits,
Cartesian limits, collision distances) anywhere in the strict priority, each acting only where
it is active (`hierarchical_solve`). With no bound active its command is the nullspace
composer's (without that composer's velocity saturation: here a `VelocityLimit` is a level).

`add_qp_law` builds it from a law string in which limits are named like controllers:

    add_qp_law(builder, "rom <| kc <| pos <| joints", primitives, limits={"joints": joint_limit})

Limits the law does not name go above every level, in the order given; ``v_max`` adds a
`VelocityLimit` above them all. Dexter's laws keep the `NullspaceComposer` (`add_law`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from dexter_drake.control.composers.hierarchical import (
    HierarchicalResult,
    QPFailedError,
    hierarchical_solve,
)
from dexter_drake.control.limits.bounds import Bounds

_OPERATOR = re.compile(r"\s*(?:<\||◁)\s*")


class HierarchicalQPComposer(LeafSystem):
    """Strict priority over task and bounds levels (`hierarchical_solve`), most superior first.

    kinds: per level "task" (inputs ``jacobian_k``, ``error_k``, as a `Primitive` publishes them)
    or "bounds" (input ``bounds_k``, as a `Limit` publishes it). damping: each task level's
    singularity-robust damping (one for all, or one per level; ignored for bounds levels); None:
    each level's own, as its `Primitive` publishes it (`NullspaceComposer`). lm_damping: each task
    level's error-scaled damping (`hierarchical_solve`); None: each level's own.
    Outputs ``velocity`` (n) and ``diagnostics`` (a `HierarchicalResult`).

    settle: damp the levels below the most superior task level by the fraction s of its desired
    rate that level gets, q̇ = q̇_0 + s·(q̇_all − q̇_0), as `JointLimitedComposer`'s settle does
    (q̇_0 the hierarchy solved down to that level; s = clip(e_0ᵀJ_0 q̇_0/‖e_0‖², 0, 1)). Both q̇_0
    and q̇_all satisfy every bounds level above that task, and so does their blend; a bounds level
    below it can be left violated by the blend where s < 1.

    Ports:
        - ``jacobian_0`` (input): abstract, the m_k × n ndarray J_k of a task level k (0 the most
          superior), one per task level.
        - ``error_0`` (input): abstract, the m_k ndarray e_k of a task level k.
        - ``bounds_1`` (input): abstract, the `Bounds` of an inequality level k, one per bounds
          level (``kinds``).
        - ``velocity`` (output): vector of n, the commanded joint velocity q̇ (rad/s, m/s).
        - ``diagnostics`` (output): abstract, the `HierarchicalResult` of the solve.

    .. pydrake_system::

        name: HierarchicalQPComposer
        input_ports:
        - jacobian_0
        - error_0
        - bounds_1
        - ...
        output_ports:
        - velocity
        - diagnostics
    """

    def __init__(self, num_joints: int, kinds: Sequence[str],
                 damping: float | Sequence[float] | None = None,
                 level_names: Sequence[str] | None = None, settle: bool = False,
                 lm_damping: float | Sequence[float] | None = None):
        super().__init__()
        self.settle = settle
        if not kinds:
            raise ValueError("a HierarchicalQPComposer needs at least one level")
        unknown = [k for k in kinds if k not in ("task", "bounds")]
        if unknown:
            raise ValueError(f"level kinds are 'task' or 'bounds', got {unknown}")
        self.set_name("hierarchical_qp_composer")
        self.num_joints, self.kinds, self.damping = num_joints, list(kinds), damping
        self.lm_damping = lm_damping
        self.level_names = list(level_names or [str(k) for k in range(len(kinds))])
        n = num_joints
        self._ports = []
        for k, kind in enumerate(kinds):
            if kind == "task":
                self._ports.append((
                    self.DeclareAbstractInputPort(f"jacobian_{k}", AbstractValue.Make(np.zeros((0, n)))),
                    self.DeclareAbstractInputPort(f"error_{k}", AbstractValue.Make(np.zeros(0)))))
            else:
                self._ports.append((self.DeclareAbstractInputPort(
                    f"bounds_{k}", AbstractValue.Make(Bounds(np.zeros((0, n)), np.zeros(0), np.zeros(0)))),))
        self.DeclareVectorOutputPort("velocity", n, self._calc_velocity)
        self.DeclareAbstractOutputPort(
            "diagnostics",
            lambda: AbstractValue.Make(HierarchicalResult(np.zeros(n))),
            self._calc_diagnostics)
        self._memo_key = None
        self._memo = None
        self.velocity_output = self.GetOutputPort("velocity")
        self.hold = None

    def levels(self, context) -> list:
        """Each level's input: a (J, e) pair or a `Bounds`, most superior first."""
        out = []
        for ports in self._ports:
            if len(ports) == 2:
                out.append((ports[0].Eval(context), ports[1].Eval(context)))
            else:
                out.append(ports[0].Eval(context))
        return out

    def solve(self, context) -> HierarchicalResult:
        levels = self.levels(context)
        key = b"".join(
            (b.matrix.tobytes() + b.lower.tobytes() + b.upper.tobytes()) if isinstance(b, Bounds)
            else (b[0].tobytes() + b[1].tobytes()) for b in levels)
        if key != self._memo_key:
            tasks = [lv for lv in levels if not isinstance(lv, Bounds) and lv[0].size]
            if not tasks and not any(isinstance(lv, Bounds) and lv.matrix.size for lv in levels):
                self._memo = HierarchicalResult(np.zeros(self.num_joints))
            else:
                try:
                    self._memo = self._solved(_nonempty(levels, self.num_joints))
                except QPFailedError as e:
                    name = self.level_names[e.level] if e.level is not None else "?"
                    raise QPFailedError(
                        f"the hierarchical QP failed at level '{name}' at t = "
                        f"{context.get_time():.3f} s "
                        f"(DAQP exit flag {e.exitflag}; levels, most superior first: "
                        f"{self.level_names})", e.level, e.exitflag) from None
                except ValueError as e:
                    raise ValueError(f"{e} (levels, most superior first: {self.level_names})") from None
            self._memo_key = key
        return self._memo

    def _solved(self, levels) -> HierarchicalResult:
        result = hierarchical_solve(levels, self.damping, lm_damping=self.lm_damping)
        first = self.kinds.index("task") if "task" in self.kinds else len(levels)
        if not self.settle or first >= len(levels) - 1:
            return result
        J0, e0 = levels[first]
        head = lambda value: value if np.ndim(value) == 0 else list(value)[: first + 1]  # noqa: E731
        top = hierarchical_solve(levels[: first + 1], head(self.damping),
                                 lm_damping=head(self.lm_damping)).velocity
        ee = float(e0 @ e0)
        s = 1.0 if ee == 0.0 else min(1.0, max(0.0, float(e0 @ (J0 @ top)) / ee))
        if s >= 1.0 - 1e-12:  # the task is met (to rounding): the plain hierarchy's command
            return result
        return result.with_velocity(top + s * (result.velocity - top))

    def _calc_velocity(self, context, output) -> None:
        output.SetFromVector(self.solve(context).velocity)

    def _calc_diagnostics(self, context, output) -> None:
        output.set_value(self.solve(context))


def _nonempty(levels, n: int) -> list:
    """Levels with an empty task (0 rows, before its primitive's first tick) as a zero row."""
    return [lv if isinstance(lv, Bounds) or lv[0].size else (np.zeros((1, n)), np.zeros(1))
            for lv in levels]
