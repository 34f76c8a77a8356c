"""Wiring a law into a diagram: `add_law` (the `NullspaceComposer`), `add_qp_law` (the
`HierarchicalQPComposer`) and `connect_primitive`."""

from __future__ import annotations

from collections.abc import Mapping

from pydrake.systems.framework import DiagramBuilder

from dexter_drake.control.composers.hierarchical_qp import _OPERATOR, HierarchicalQPComposer
from dexter_drake.control.composers.nullspace import NullspaceComposer
from dexter_drake.control.law.language import Law, LawError, parse_law
from dexter_drake.control.limits.acceleration import AccelerationLimit
from dexter_drake.control.limits.limit import Limit
from dexter_drake.control.limits.velocity import VelocityLimit
from dexter_drake.control.primitives.primitive import Primitive


def add_qp_law(builder: DiagramBuilder, law: str | Law, primitives: Mapping[str, Primitive],
               limits: Mapping[str, Limit] | None = None, *, v_max=None, name: str | None = None,
               period: float | None = None, settle: bool = False) -> HierarchicalQPComposer:
    """Add a `HierarchicalQPComposer` for `law` over the already-added `primitives` and `limits`.

    The limits must be added to `builder` (this function adds the `VelocityLimit`) and their
    ``state`` / ``query_object`` inputs connected by the caller; an `AccelerationLimit`'s
    ``velocity`` input is connected here, to the composer's command.

    Args:
        builder: The diagram builder that holds the primitives and limits.
        law: The law (most subordinate first, as `parse_law` reads it); a name in it that is a key
            of `limits` is that limit's level, in its place; limits it does not name go above every
            level (the first given most superior), with a `VelocityLimit` of `v_max` above them all.
        primitives: Key in the law → the primitive, already added.
        limits: Key → the limit, already added.
        v_max: The joints' velocity bound, rad/s (or m/s), a scalar or n values; None: none.
            Keyword-only, as are the rest.
        name: The composer's name; default ``qp_composer[<law>]``.
        period: As in `add_law`: a zero-order hold of this period (s) after the composer;
            ``composer.velocity_output`` is what takes the joint velocity.
        settle: `HierarchicalQPComposer`'s.

    Returns:
        The composer, added and connected; ``velocity_output`` (and ``hold`` with a period) set.

    Raises:
        LawError: The law names no controller or one not built, the primitives or a limit command
            other joints, a non-positive period, or a malformed law.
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
    keys = iter(parsed.names)  # a controller's key without its parameters ("kc(gain=5)" → "kc")
    order = [t if t in limits else next(keys) for t in tokens][::-1]  # most superior first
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


def connect_primitive(builder: DiagramBuilder, station_system, primitive: Primitive) -> None:
    """Wire a primitive's standard inputs to the station's exported outputs of the same names.

    Args:
        builder: The diagram builder holding both.
        station_system: The station (any system exporting ``state`` and, where the primitive
            needs them, ``query_object`` and ``contact_results``).
        primitive: The primitive, already added.
    """
    for name in ("state", "query_object", "contact_results"):
        if primitive.HasInputPort(name):
            builder.Connect(station_system.GetOutputPort(name), primitive.GetInputPort(name))


def add_law(builder: DiagramBuilder, law: str | Law, primitives: Mapping[str, Primitive], *,
            v_max=None, name: str | None = None, joint_limits=None,
            settle: bool = False, period: float | None = None) -> NullspaceComposer:
    """Add a NullspaceComposer for `law` fed by the already-added `primitives` (by name).

    Every primitive must command the same joints in the same order. Each level's damping is its
    primitive's `Primitive.damping`.

    With a period, a `ZeroOrderHold` of period T follows the composer: the held joint velocity
    q̇(t) = q̇(kT) for kT ≤ t < (k+1)T, and the primitives and the composer are evaluated once per
    period (at the hold's update) instead of at every stage of a continuous plant's integrator.
    Connect ``composer.velocity_output`` to what takes the joint velocity: the hold's output with a
    period, the composer's own ``velocity`` port without one (a discrete consumer such as
    `CommandIntegrator` already samples the law at its own period).

    Args:
        builder: The diagram builder holding the primitives.
        law: A law string, or a parsed `Law`.
        primitives: Key in the law → the primitive, already added.
        v_max: The joints' velocity bound, rad/s (or m/s), a scalar or n values; None: none.
            Keyword-only, as are the rest.
        name: The composer's name; default ``composer[<law>]``.
        joint_limits: (q_min, q_max, period) of the commanded joints, to stop them at their limits
            (a `JointLimitedComposer`; the caller connects its ``positions`` input).
        settle: With joint_limits only: damp the subordinate levels by the fraction of its desired
            rate the most superior level gets (`JointLimitedComposer`; an error-dependent damping,
            see its module docstring).
        period: The control period T (s) at which the law is sampled.

    Returns:
        The composer, added and connected; ``velocity_output`` (and ``hold`` with a period) set.

    Raises:
        LawError: A malformed law, a controller not built, primitives commanding other joints,
            `settle` without `joint_limits`, or a non-positive period.
    """
    if isinstance(law, str):
        law = parse_law(law)
    missing = [n for n in law.names if n not in primitives]
    if missing:
        raise LawError(f"law '{law}' needs controller(s) {missing} that were not built")
    order = law.priority_order
    first = primitives[order[0]].joints
    for n in order[1:]:
        if [j.index() for j in primitives[n].joints.joints] != [j.index() for j in first.joints]:
            raise LawError(f"law '{law}': '{n}' commands joints {primitives[n].joints.names}, "
                           f"'{order[0]}' commands {first.names}")
    kwargs = dict(v_max=v_max, damping=[primitives[n].damping for n in order], level_names=list(order))
    if joint_limits is None:
        if settle:
            raise LawError("settle needs joint_limits (a JointLimitedComposer)")
        composer = NullspaceComposer(len(first), len(order), **kwargs)
    else:
        from dexter_drake.control.composers.joint_limited import JointLimitedComposer

        composer = JointLimitedComposer(len(first), len(order), *joint_limits, settle=settle, **kwargs)
    composer.set_name(name or f"composer[{law}]")
    builder.AddSystem(composer)
    for k, n in enumerate(order):
        builder.Connect(primitives[n].GetOutputPort("jacobian"), composer.GetInputPort(f"jacobian_{k}"))
        builder.Connect(primitives[n].GetOutputPort("error"), composer.GetInputPort(f"error_{k}"))
    composer.velocity_output = composer.GetOutputPort("velocity")
    if period is not None:
        if not period > 0:
            raise LawError(f"the law's period must be positive, got {period}")
        from pydrake.systems.primitives import ZeroOrderHold

        hold = builder.AddSystem(ZeroOrderHold(period, len(first)))
        hold.set_name(f"{composer.get_name()}_hold")
        builder.Connect(composer.GetOutputPort("velocity"), hold.get_input_port())
        composer.hold = hold
        composer.velocity_output = hold.get_output_port()
    return composer
