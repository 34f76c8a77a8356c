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
from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from dexter_drake.control.hierarchical import Bounds, HierarchicalResult, hierarchical_solve
from dexter_drake.control.law import Law, LawError, parse_law
from dexter_drake.control.limits import AccelerationLimit, Limit, VelocityLimit
from dexter_drake.control.primitive import Primitive

_OPERATOR = re.compile(r"\s*(?:<\||◁)\s*")


class HierarchicalQPComposer(LeafSystem):
    """Strict priority over task and bounds levels (`hierarchical_solve`), most superior first.

    kinds: per level "task" (inputs ``jacobian_k``, ``error_k``, as a `Primitive` publishes them)
    or "bounds" (input ``bounds_k``, as a `Limit` publishes it). damping: each task level's
    singularity-robust damping (one for all, or one per level; ignored for bounds levels).
    Outputs ``velocity`` (n) and ``diagnostics`` (a `HierarchicalResult`).

    settle: damp the levels below the most superior task level by the fraction s of its desired
    rate that level gets, q̇ = q̇_0 + s·(q̇_all − q̇_0), as `JointLimitedComposer`'s settle does
    (q̇_0 the hierarchy solved down to that level; s = clip(e_0ᵀJ_0 q̇_0/‖e_0‖², 0, 1)). Both q̇_0
    and q̇_all satisfy every bounds level above that task, and so does their blend; a bounds level
    below it can be left violated by the blend where s < 1.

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

    def __init__(self, num_joints: int, kinds: Sequence[str], damping: float | Sequence[float] = 1e-3,
                 level_names: Sequence[str] | None = None, settle: bool = False):
        super().__init__()
        self.settle = settle
        if not kinds:
            raise ValueError("a HierarchicalQPComposer needs at least one level")
        unknown = [k for k in kinds if k not in ("task", "bounds")]
        if unknown:
            raise ValueError(f"level kinds are 'task' or 'bounds', got {unknown}")
        self.set_name("hierarchical_qp_composer")
        self.num_joints, self.kinds, self.damping = num_joints, list(kinds), damping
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
                except ValueError as e:
                    raise ValueError(f"{e} (levels, most superior first: {self.level_names})") from None
            self._memo_key = key
        return self._memo

    def _solved(self, levels) -> HierarchicalResult:
        result = hierarchical_solve(levels, self.damping)
        first = self.kinds.index("task") if "task" in self.kinds else len(levels)
        if not self.settle or first >= len(levels) - 1:
            return result
        J0, e0 = levels[first]
        damping = self.damping if np.ndim(self.damping) == 0 else list(self.damping)[: first + 1]
        top = hierarchical_solve(levels[: first + 1], damping).velocity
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


def add_qp_law(builder: DiagramBuilder, law: str | Law, primitives: Mapping[str, Primitive],
               limits: Mapping[str, Limit] | None = None, v_max=None, name: str | None = None,
               period: float | None = None, settle: bool = False) -> HierarchicalQPComposer:
    """Add a `HierarchicalQPComposer` for `law` over the already-added `primitives` and `limits`.

    law: the law (most subordinate first, as `parse_law` reads it); a name in it that is a key of
    `limits` is that limit's level, in its place; limits it does not name go above every level
    (the first given most superior), with a `VelocityLimit` of `v_max` above them all. The limits
    must be added to `builder` (this function adds the `VelocityLimit`) and their ``state`` /
    ``query_object`` inputs connected by the caller; an `AccelerationLimit`'s ``velocity`` input
    is connected here, to the composer's command. period: as in `add_law` (a zero-order hold
    after the composer; ``composer.velocity_output`` is what takes the joint velocity).
    settle: `HierarchicalQPComposer`'s.
    """
    limits = dict(limits or {})
    tokens = _OPERATOR.split(str(law).strip())
    controllers = [t for t in tokens if t not in limits]
    if not controllers:
        raise LawError(f"law '{law}' names no controller")
    parsed = parse_law(" <| ".join(controllers))
    missing = [n for n in parsed.names if n not in primitives]
    if missing:
        raise LawError(f"law '{law}' needs controller(s) {missing} that were not built")
    order = list(reversed(tokens))  # most superior first
    unnamed = [key for key in limits if key not in order]
    first = primitives[parsed.priority_order[0]]
    n = first.num_joints
    for key in parsed.priority_order[1:]:
        if [j.index() for j in primitives[key].joints.joints] != [j.index() for j in first.joints.joints]:
            raise LawError(f"law '{law}': '{key}' commands joints {primitives[key].joints.names}, "
                           f"'{parsed.priority_order[0]}' commands {first.joints.names}")
    if v_max is not None:
        velocity = builder.AddSystem(VelocityLimit(n, v_max))
        limits = {"v_max": velocity, **limits}
        unnamed = ["v_max", *unnamed]
    order = unnamed + order
    for key in order:
        if key in limits and limits[key].num_joints != n:
            raise LawError(f"limit '{key}' bounds {limits[key].num_joints} joints, the law commands {n}")
    kinds = ["bounds" if key in limits else "task" for key in order]
    damping = [1.0 if key in limits else primitives[key].damping for key in order]
    composer = builder.AddSystem(HierarchicalQPComposer(n, kinds, damping, order, settle))
    composer.set_name(name or f"qp_composer[{' <| '.join(reversed(order))}]")
    for k, key in enumerate(order):
        if key in limits:
            builder.Connect(limits[key].get_output_port(0), composer.GetInputPort(f"bounds_{k}"))
            if isinstance(limits[key], AccelerationLimit):
                builder.Connect(composer.GetOutputPort("velocity"), limits[key].GetInputPort("velocity"))
        else:
            builder.Connect(primitives[key].GetOutputPort("jacobian"), composer.GetInputPort(f"jacobian_{k}"))
            builder.Connect(primitives[key].GetOutputPort("error"), composer.GetInputPort(f"error_{k}"))
    if period is not None:
        if not period > 0:
            raise LawError(f"the law's period must be positive, got {period}")
        from pydrake.systems.primitives import ZeroOrderHold

        hold = builder.AddSystem(ZeroOrderHold(period, n))
        hold.set_name(f"{composer.get_name()}_hold")
        builder.Connect(composer.GetOutputPort("velocity"), hold.get_input_port())
        composer.hold = hold
        composer.velocity_output = hold.get_output_port()
    return composer
