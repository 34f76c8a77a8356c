"""Reach with a control law on any robot model: the control basis in closed loop, kinematically.

Every ``--task`` frame's origin is driven to its target by φ_pos under the law (default
φ_rom ◁ φ_kc ◁ φ_pos, Eq. 9 without φ_obs). A task may also give the frame's orientation in the
world (Drake `RollPitchYaw`, rad); φ_orient then drives R_WF to it, and the default law puts it as
its own level just below position, φ_rom ◁ φ_kc ◁ φ_orient ◁ φ_pos, so that the orientation is
met only with the joints the position leaves free (no weighting of radians against metres).

A task may also be relative, ``A/B``: frame A's pose in frame B (target and rotation in B's
frame; `PointTarget.relative_to`). ``pose`` puts a frame's position and orientation in one level,
the orientation rows scaled to metres by `ReachConfig.pose_length`. A law's levels may carry
parameters, ``pos[F](gain=2, weight=[1, 1, 0.5])`` (each factory of `REACH_PRIMITIVES` declares
the ones it takes, `PrimitiveRegistry`), and a law may come from a
YAML law file (`law_file_tasks` takes its targets). Mimic joints move with their leaders.

Instances in the law name the frame a primitive acts on: ``pos[F]`` drives only task frame F,
``orient[F]`` only F's orientation, ``kc[F]`` conditions F's chain alone; plain ``pos`` drives
every task frame, plain ``orient`` the one task with an orientation. Every task frame must be
driven by some position level, and every task orientation by some orientation level.

The loop is a Drake diagram: the primitives read the robot's configuration, a
`JointLimitedComposer` composes them in strict priority (clamping joints at their position
limits), and `CommandIntegrator` integrates the commanded joint velocity to
positions at the control period T by explicit Euler, q[k+1] = q[k] + T·q̇[k] (kinematic: no
dynamics, no contact; the other joints hold their initial positions; the plant's velocities read
as zero). The integration is exact for the commanded velocity held over each period, so at every
tick J q̇ = e holds to solver precision and the task's course differs from the continuous one by
O(T) (first-order Euler).

`build_reach` returns the diagram and its handles; `run_reach` runs it and returns the plain data
the ``dexter-drake reach`` command prints (schema in `run_reach`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, MeshcatVisualizer, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Joint
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, LogVectorOutput, VectorLogSink

from dexter_drake.control.composers.hierarchical import QPFailedError
from dexter_drake.control.composers.joint_limited import JointLimitedComposer
from dexter_drake.control.drivers.integrator import CommandIntegrator
from dexter_drake.control.fields.joints import CommandedJoints
from dexter_drake.control.fields.kinematics import ChainKinematics, inboard_joints
from dexter_drake.control.fields.manipulability import manipulability
from dexter_drake.control.fields.range_of_motion import rom_potential
from dexter_drake.control.law.language import Law, LawError, parse_law, split_instance
from dexter_drake.control.law.registry import PrimitiveRegistry
from dexter_drake.control.law.wiring import add_law, add_qp_law
from dexter_drake.control.limits.acceleration import AccelerationLimit
from dexter_drake.control.limits.cartesian_position import CartesianPositionLimit
from dexter_drake.control.limits.collision_distance import CollisionDistanceLimit
from dexter_drake.control.limits.joint_position import JointPositionLimit
from dexter_drake.control.primitives.collision import CollisionAvoidance, has_collision_geometry
from dexter_drake.control.primitives.manipulability import ManipulabilityController
from dexter_drake.control.primitives.orientation import OrientationController
from dexter_drake.control.primitives.position import PointTarget, PositionController, orientation_error
from dexter_drake.control.primitives.primitive import Primitive
from dexter_drake.control.primitives.range_of_motion import RangeOfMotionController
from dexter_drake.errors import DexterDrakeError
from dexter_drake.robots.loading import LoadedRobot

DEFAULT_LAW = "rom <| kc <| pos"
# What each law name needs that a bare robot model may not have.
UNSUPPORTED = {
    "vc": "vc needs a stereo camera pair (the model has no cameras)",
    "track": "track needs cameras (the model has none)",
    "wc": "wc needs hands and an object to grasp",
}


class ReachError(DexterDrakeError, ValueError):
    """Bad input for a reach: the message is one line naming what is wrong."""


@dataclass
class ReachConfig:
    """Gains and timing of a reach (SI units)."""

    duration: float = 6.0  # s
    period: float = 0.01  # s, control period = Euler step
    tolerance_m: float = 1e-3  # a task is converged below this final error
    tolerance_rad: float = 1e-3  # and, with an orientation, below this final angle
    kp: float = 4.0  # 1/s, φ_pos position gain
    max_speed: float = 0.5  # m/s, φ_pos speed cap per frame
    # φ_pos's singularity-robust damping (relative, `prioritized_solve`): singular values below
    # pos_damping·‖J‖_F are damped. Dexter's 1e-3 lets an outstretched arm reaching for an
    # unreachable target command ~100× its velocity limit along the singular direction, and the
    # saturation that keeps the command's direction then slows every other direction alike.
    pos_damping: float = 0.05
    # φ_orient's (below φ_pos): 1e-3. With 0.05 its weak directions in φ_pos's nullspace were
    # damped enough to leave Baxter's wrist at its limit (docs/benchmarks.md).
    orient_damping: float = 1e-3
    # φ_pos's error-scaled damping λ (1/m², pink's and mink's ``lm_damping``): its level is inverted
    # with μ = λ‖p_T − p‖² added to every σ² (the primitive's lm_damping is λ/k_p², its error being
    # k_p(p_T − p)). Far from the target the position leaves the levels below it (φ_orient) room,
    # instead of taking the whole velocity budget; at the target it is exact. It also bounds the
    # command of an outstretched arm at an unreachable target (the large error damps it), which
    # a fixed damping of 0.05 did before (docs/benchmarks.md).
    lm_damping: float = 1.0
    # φ_kc: q̇ = α ∇κ_m in its level. 20 (Dexter: 5): at 5 the conditioning moved κ_m by under 1 %
    # on some 6- and 7-joint arms in 6 s (docs/benchmarks.md, scripts/benchmarks/kc_margin.py).
    kc_gain: float = 20.0
    kr: float = 2.0  # 1/s, φ_orient gain: ω = k_r·θ·a
    max_rate: float = 1.0  # rad/s, φ_orient turn-rate cap per frame
    # pose (position and orientation in one level): the orientation rows are scaled by this
    # length (m/rad) before damping, so that a radian weighs as this many metres (on Panda pose
    # targets at 94 % of the reach 0.3-1 m converged best; docs/benchmarks.md).
    pose_length: float = 0.5
    rom_gain: float = 2.0  # φ_rom
    # Damp the subordinate levels where the most superior task cannot be met (`JointLimitedComposer`
    # settle): without it, the arm at an unreachable target ends reversing its velocity every tick.
    settle: bool = True
    # "nullspace": `JointLimitedComposer` (clamping at the joint limits); "qp": the
    # `HierarchicalQPComposer` with the joint position limits (and velocity limits, and with
    # accel_limit an acceleration limit, rad/s²) as inequality levels above the law.
    composer: str = "nullspace"
    accel_limit: float | None = None
    # With composer "qp" only: keep every monitored collision pair at least this far apart (m; a
    # `CollisionDistanceLimit`, the model's collision geometry), and frames' origins in boxes
    # [(frame, (x, y, z) lower, (x, y, z) upper)] (world, m; `CartesianPositionLimit`s).
    min_distance: float | None = None
    cartesian_limits: list = field(default_factory=list)


# The largest min_distance: a metre is more than any robot's links are from one another, and a
# collision pair farther than the clearance (plus 5 cm) is not even monitored.
MAX_MIN_DISTANCE_M = 1.0


@dataclass
class ReachTask:
    """Drive `frame`'s origin to `target` (world, m) and, given `rpy`, its rotation in the world
    to RollPitchYaw(rpy) (rad)."""

    frame: str
    target: tuple[float, float, float]
    rpy: tuple[float, float, float] | None = None

    def rotation(self) -> RotationMatrix | None:
        """R_WT, the target rotation, or None for a position-only task."""
        return None if self.rpy is None else RollPitchYaw(np.asarray(self.rpy, float)).ToRotationMatrix()


def law_file_tasks(content, tasks: Sequence[ReachTask] = ()) -> list[ReachTask]:
    """`tasks` and the targets a law file's levels give (`dexter_drake.control.law.file`): a pos
    level's X,Y,Z (or X,Y,Z,R,P,Y), an orient level's R,P,Y, a pose level's X,Y,Z,R,P,Y, merged
    by frame. A frame given by both a --task and the file, or a level's target of the wrong
    size, raises ReachError."""
    sizes = {"pos": (3, 6), "orient": (3,), "pose": (6,)}
    positions, rotations = {}, {}
    for primitive, frame, target in content.targets():
        if primitive not in sizes or len(target) not in sizes[primitive]:
            allowed = " or ".join(map(str, sizes.get(primitive, ())))
            raise ReachError(f"law file: the target of {primitive}[{frame}] has {len(target)} "
                             f"numbers" + (f" (expected {allowed})" if allowed else
                                           f"; {primitive} takes no target"))
        if primitive == "orient":
            parts = {"rpy": target}
        else:
            parts = {"xyz": target[:3], **({"rpy": target[3:]} if len(target) == 6 else {})}
        for part, values in parts.items():
            found = positions if part == "xyz" else rotations
            if frame in found and found[frame] != values:
                raise ReachError(f"law file: two different targets for frame '{frame}'")
            found[frame] = values
    given = [t.frame for t in tasks]
    out = list(tasks)
    for frame in dict.fromkeys([*positions, *rotations]):
        if frame in given:
            raise ReachError(f"frame '{frame}' has a target in the law file and a --task")
        if frame not in positions:
            raise ReachError(f"law file: frame '{frame}' has an orientation target but no "
                             f"position target (give pos[{frame}] a target)")
        rpy = rotations.get(frame)
        out.append(ReachTask(frame, tuple(positions[frame]), None if rpy is None else tuple(rpy)))
    return out


def default_law(tasks: Sequence[ReachTask]) -> str:
    """φ_rom ◁ φ_kc ◁ φ_pos, with each task orientation as its own level just below φ_pos
    (one task: plain ``orient``; several: ``orient[F]``, the first task's the most superior)."""
    oriented = [t.frame for t in tasks if t.rpy is not None]
    if not oriented:
        return DEFAULT_LAW
    if len(oriented) == 1:
        return "rom <| kc <| orient <| pos"
    return " <| ".join(["rom", "kc", *[f"orient[{f}]" for f in reversed(oriented)], "pos"])



@dataclass
class Reach:
    """A built reach: the diagram and the handles `run_reach` and the tests need."""

    diagram: Diagram
    robot: LoadedRobot
    law: Law
    joints: CommandedJoints
    tasks: list[ReachTask]
    primitives: dict[str, Primitive]
    composer: JointLimitedComposer  # or a HierarchicalQPComposer (ReachConfig.composer "qp")
    integrator: CommandIntegrator
    logger: VectorLogSink
    config: ReachConfig
    meshcat: Meshcat | None = None
    visualizer: MeshcatVisualizer | None = None
    task_frames: list = field(default_factory=list)
    velocity_logger: VectorLogSink | None = None  # the composer's q̇ at every sample
    task_frame_pairs: list[TaskFrame] = field(default_factory=list)  # each task's A, and B or None
    context: object | None = None  # the diagram context of the last `run_reach` (its logs)

    @property
    def plant(self) -> MultibodyPlant:
        return self.robot.plant


def default_joints(plant: MultibodyPlant, frames, couplers=()) -> list[Joint]:
    """Every 1-DOF joint on the chains from the root to `frames`, root to tip, frame by frame; a
    mimic joint (a follower of one of `couplers`) is represented by its leader."""
    leader_of = {c.follower.index(): c.leader for c in couplers}
    joints, seen = [], set()
    for frame in frames:
        for joint in inboard_joints(plant, frame):
            joint = leader_of.get(joint.index(), joint)
            if joint.num_velocities() == 1 and joint.index() not in seen:
                seen.add(joint.index())
                joints.append(joint)
    return joints


def mid_range(joints: CommandedJoints) -> np.ndarray:
    """The middle of each joint's range (rad or m); for a joint with an infinite limit (a continuous
    revolute joint), 0 brought into its range (0 where both limits are infinite)."""
    lo, hi = joints.lower_limits(), joints.upper_limits()
    bounded = np.isfinite(lo) & np.isfinite(hi)
    mid = (np.where(bounded, lo, 0.0) + np.where(bounded, hi, 0.0)) / 2
    return np.where(bounded, mid, np.clip(0.0, lo, hi))


def _frame(robot: LoadedRobot, name: str):
    plant = robot.plant
    if not plant.HasFrameNamed(name, robot.model):
        raise ReachError(f"unknown frame '{name}' (known: {', '.join(robot.frame_names())})")
    return plant.GetFrameByName(name, robot.model)


def _resolve_joints(robot: LoadedRobot, names: Sequence[str] | None, frames) -> CommandedJoints:
    plant = robot.plant
    if names is None:
        joints = default_joints(plant, frames, robot.couplers)
    else:
        known = robot.joint_names()
        joints = []
        for name in names:
            if name not in known:
                raise ReachError(f"unknown joint '{name}' (known: {', '.join(known)})")
            joints.append(plant.GetJointByName(name, robot.model))
    try:
        return CommandedJoints.of(plant, joints, robot.couplers)
    except ValueError as e:
        raise ReachError(str(e)) from None


def _check_q0(joints: CommandedJoints, q0) -> np.ndarray:
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (len(joints),):
        raise ReachError(f"--q0 has {q0.size} values for {len(joints)} joints ({', '.join(joints.names)})")
    if not np.isfinite(q0).all():
        raise ReachError("--q0 must be finite")
    lo, hi = joints.lower_limits(), joints.upper_limits()
    for name, q, a, b in zip(joints.names, q0, lo, hi, strict=True):
        if not a <= q <= b:
            raise ReachError(f"q0 of joint '{name}' is {q:g}, outside its limits [{a:g}, {b:g}]")
    return q0


@dataclass(frozen=True)
class TaskFrame:
    """A task's frames: `frame` (A) driven in the world, or in `base` (B) for a relative task
    ``A/B``; `key` is the task's name in a law (``pos[key]``), `oriented` whether it has an
    orientation target."""

    key: str
    frame: object  # pydrake Frame
    base: object | None = None
    oriented: bool = False


def _instance_task(tasks: Sequence[TaskFrame], instance: str, what: str) -> TaskFrame:
    for task in tasks:
        if task.key == instance:
            return task
    raise ReachError(f"law controller {what}[{instance}]: no --task for frame '{instance}'"
                     + (" with an orientation" if what == "orient" else ""))


def _position(robot: LoadedRobot, joints: CommandedJoints, tasks, config: ReachConfig,
              instance: str | None, orientation: bool) -> Primitive:
    """φ_pos on every task (or the `instance` one); with `orientation` (``pose``) the oriented
    tasks' orientation rows too, scaled by `config.pose_length`."""
    if instance is not None:
        tasks = [_instance_task(tasks, instance, "pose" if orientation else "pos")]
    targets = [PointTarget(t.frame, orientation=orientation and t.oriented, relative_to=t.base)
               for t in tasks]
    pos = PositionController(robot.plant, joints, targets, kp=config.kp, kr=config.kr,
                             max_speed=config.max_speed,
                             length=config.pose_length if orientation else 1.0)
    pos.damping = config.pos_damping
    pos.lm_damping = config.lm_damping / config.kp**2
    return pos


def _with(config: ReachConfig, **changes) -> ReachConfig:
    """`config` with the changes that are given (not None)."""
    given = {k: float(v) for k, v in changes.items() if v is not None}
    return dataclasses.replace(config, **given) if given else config


def _reach_pos(robot: LoadedRobot, joints: CommandedJoints, tasks, config: ReachConfig,
               instance: str | None = None, *, gain: float | None = None,
               max_speed: float | None = None) -> Primitive:
    """φ_pos, operational-space position control of the task frames (gain: ReachConfig.kp)."""
    return _position(robot, joints, tasks, _with(config, kp=gain, max_speed=max_speed), instance,
                     orientation=False)


def _reach_pose(robot: LoadedRobot, joints: CommandedJoints, tasks, config: ReachConfig,
                instance: str | None = None, *, gain: float | None = None,
                max_speed: float | None = None, kr: float | None = None,
                length: float | None = None) -> Primitive:
    """φ_pos with orientation: a frame's position and orientation in one level (6 rows)."""
    changes = {"kp": gain, "max_speed": max_speed, "kr": kr, "pose_length": length}
    return _position(robot, joints, tasks, _with(config, **changes), instance, orientation=True)


def _reach_orient(robot: LoadedRobot, joints: CommandedJoints, tasks, config: ReachConfig,
                  instance: str | None = None, *, gain: float | None = None,
                  max_rate: float | None = None) -> Primitive:
    """φ_orient on a task frame (of the tasks with an orientation). The target rotation is set by
    `build_reach` (``R_WT``)."""
    config = _with(config, kr=gain, max_rate=max_rate)
    oriented = [t for t in tasks if t.oriented]
    if instance is not None:
        task = _instance_task(oriented, instance, "orient")
    elif len(oriented) == 1:
        task = oriented[0]
    elif not oriented:
        raise ReachError("law controller orient needs a task with an orientation "
                         "(--task FRAME=X,Y,Z,R,P,Y)")
    else:
        raise ReachError(f"law controller orient: {len(oriented)} tasks have an orientation; "
                         f"name one per level, orient[FRAME]")
    orient = OrientationController(robot.plant, joints, task.frame, gain=config.kr,
                                   max_rate=config.max_rate, relative_to=task.base)
    orient.damping = config.orient_damping
    return orient


def _reach_kc(robot: LoadedRobot, joints: CommandedJoints, tasks, config: ReachConfig,
              instance: str | None = None, *, gain: float | None = None) -> Primitive:
    if instance is not None:
        frames = [_frame(robot, instance)]
    else:  # the world tasks' frames that independent joints move (all, if none is)
        frames = list({t.frame.index(): t.frame for t in tasks}.values())
        free = [f for f in frames if not joints.followers_moving(f)
                and any(t.base is None and t.frame.index() == f.index() for t in tasks)]
        frames = free or frames
    return ManipulabilityController(robot.plant, joints, frames,
                                    gain=config.kc_gain if gain is None else gain)


def _reach_obs(robot: LoadedRobot, joints: CommandedJoints, tasks, config: ReachConfig) -> Primitive:
    if not has_collision_geometry(robot.plant):
        raise ReachError("law controller obs needs collision geometry; the model has none Drake can use")
    return CollisionAvoidance(robot.plant, joints)


def _reach_rom(robot: LoadedRobot, joints: CommandedJoints, tasks, config: ReachConfig, *,
               gain: float | None = None) -> Primitive:
    return RangeOfMotionController(robot.plant, joints, gain=config.rom_gain if gain is None else gain)


REACH_PRIMITIVES = PrimitiveRegistry({
    "pos": _reach_pos,
    "pose": _reach_pose,
    "orient": _reach_orient,
    "kc": _reach_kc,
    "rom": _reach_rom,
    "obs": _reach_obs,
})
"""The law names `reach` builds on any robot, from (robot, commanded joints, the tasks'
`TaskFrame`s, config); ``pos``, ``pose``, ``orient`` and ``kc`` also as instances ``name[FRAME]``
(``instance=FRAME``; a relative task's FRAME is ``A/B``). Each factory's keyword-only arguments
are the law parameters it takes (``gain`` is ReachConfig's kp, kr, kc_gain or rom_gain), besides
``weight``, ``damping`` and ``lm_damping``."""


def _make_primitive(name: str, robot: LoadedRobot, joints: CommandedJoints, tasks,
                    config: ReachConfig, parameters: dict | None = None) -> Primitive:
    base, _ = split_instance(name)
    if base in UNSUPPORTED:
        raise ReachError(f"law controller {UNSUPPORTED[base]}")
    if name not in REACH_PRIMITIVES:
        raise ReachError(f"law controller '{name}' is not supported by reach")
    try:
        return REACH_PRIMITIVES.build(name, robot, joints, tasks, config, parameters=parameters)
    except ReachError:
        raise
    except ValueError as e:  # LawError included: a bad parameter, an instance of a primitive that takes none
        raise ReachError(f"law controller {name}: {e}") from None


def _task_frames(robot: LoadedRobot, tasks: Sequence[ReachTask]) -> list[TaskFrame]:
    out = []
    for t in tasks:
        frame, sep, base = t.frame.partition("/")
        if sep and (not frame or not base or "/" in base):
            raise ReachError(f"a relative task is FRAME/BASE, got '{t.frame}'")
        A, B = _frame(robot, frame), _frame(robot, base) if sep else None
        if B is not None and A.index() == B.index():
            raise ReachError(f"relative task '{t.frame}': a frame relative to itself")
        out.append(TaskFrame(t.frame, A, B, t.rpy is not None))
    return out


def build_reach(robot: LoadedRobot, tasks: Sequence[ReachTask], law: str | Law | None = None,
                joints: Sequence[str] | None = None, q0=None, config: ReachConfig | None = None,
                meshcat: Meshcat | None = None) -> Reach:
    """The closed-loop reach diagram for `robot` (module docstring); `law` (a law string or a
    `Law`, e.g. a law file's) None: `default_law`. Raises ReachError."""
    config = config or ReachConfig()
    if not tasks:
        raise ReachError("at least one --task FRAME=X,Y,Z is needed")
    names = [t.frame for t in tasks]
    if len(set(names)) != len(names):
        raise ReachError(f"a frame is given two targets: {names}")
    for t in tasks:
        if len(t.target) != 3 or not np.isfinite(t.target).all():
            raise ReachError(f"target of '{t.frame}' must be three finite numbers")
        if t.rpy is not None and (len(t.rpy) != 3 or not np.isfinite(t.rpy).all()):
            raise ReachError(f"orientation of '{t.frame}' must be three finite angles (roll, pitch, yaw)")
    law = default_law(tasks) if law is None else law
    if not (config.duration > 0 and config.period > 0 and math.isfinite(config.duration)):
        raise ReachError("duration and period must be positive")
    try:
        parsed = law if isinstance(law, Law) else parse_law(law)
    except LawError as e:
        raise ReachError(str(e)) from None
    if "pos" not in parsed.primitives and "pose" not in parsed.primitives:
        raise ReachError(f"law '{parsed}' has no pos: nothing drives the task frames")
    plant = robot.plant
    task_frames = _task_frames(robot, tasks)
    frames = [t.frame for t in task_frames]
    bases = [t.base for t in task_frames if t.base is not None]
    commanded = _resolve_joints(robot, joints, frames + bases)
    for f in frames:
        try:
            commanded.chain_to(f)
        except ValueError as e:
            raise ReachError(str(e)) from None
    q_c0 = mid_range(commanded) if q0 is None else _check_q0(commanded, q0)
    lo, hi = commanded.lower_limits(), commanded.upper_limits()
    if q0 is None and not (np.all(lo <= q_c0) and np.all(q_c0 <= hi)):
        raise ReachError("the joints' mid-range posture is outside their limits")
    q_full0 = plant.GetPositions(plant.CreateDefaultContext())
    commanded.full_positions(q_full0, q_c0)  # the mimic joints too

    builder = DiagramBuilder()
    scene_graph = robot.scene_graph
    if scene_graph is not None:
        builder.AddSystem(scene_graph)
    integrator = builder.AddSystem(CommandIntegrator(plant, commanded, q_full0, config.period))
    primitives = {}
    for name in sorted(set(parsed.names)):
        built = _make_primitive(name, robot, commanded, task_frames, config,
                                parsed.parameters_of(name))
        built.set_name(name)  # the law's key, also where a default name was taken
        primitive = builder.AddSystem(built)
        builder.Connect(integrator.GetOutputPort("state"), primitive.GetInputPort("state"))
        if primitive.HasInputPort("query_object"):
            builder.Connect(scene_graph.get_query_output_port(), primitive.GetInputPort("query_object"))
        primitives[name] = primitive
    # X_WT (X_BT for a relative task): the target position, and rotation where one is given.
    targets = [RigidTransform(RotationMatrix() if t.rpy is None else t.rotation(),
                              np.asarray(t.target, float)) for t in tasks]
    task_of = {_task_key(t.frame, t.base): k for k, t in enumerate(task_frames)}
    driven, turned = set(), set()
    for primitive in primitives.values():
        if isinstance(primitive, PositionController):
            ks = [task_of[_task_key(t.frame, t.relative_to)] for t in primitive.targets]
            driven.update(ks)
            turned.update(k for k, t in zip(ks, primitive.targets, strict=True) if t.orientation)
            source = builder.AddSystem(ConstantValueSource(AbstractValue.Make([targets[k] for k in ks])))
            builder.Connect(source.get_output_port(), primitive.GetInputPort("reference"))
        elif isinstance(primitive, OrientationController):
            k = task_of[_task_key(primitive.frame, primitive.relative_to)]
            turned.add(k)
            primitive.R_WT = tasks[k].rotation()
    for k, t in enumerate(tasks):
        if k not in driven:
            raise ReachError(f"law '{parsed}' drives no position of task frame '{t.frame}' "
                             f"(add pos[{t.frame}] or a plain pos)")
        if t.rpy is not None and k not in turned:
            raise ReachError(f"law '{parsed}' has no orient for the orientation of task frame "
                             f"'{t.frame}' (add orient[{t.frame}] or pose[{t.frame}])")
    v_max = commanded.velocity_limits()
    v_max = v_max if np.isfinite(v_max).any() else None
    if config.composer == "qp":
        composer = _add_qp_composer(builder, robot, parsed, primitives, integrator, commanded, v_max, config)
    elif config.composer == "nullspace":
        composer = add_law(builder, parsed, primitives, v_max=v_max,
                           joint_limits=(lo, hi, config.period), settle=config.settle)
        builder.Connect(integrator.GetOutputPort("commanded_positions"), composer.GetInputPort("positions"))
    else:
        raise ReachError(f"unknown composer '{config.composer}' (known: nullspace, qp)")
    builder.Connect(composer.GetOutputPort("velocity"), integrator.GetInputPort("velocity"))
    logger = LogVectorOutput(integrator.GetOutputPort("commanded_positions"), builder, config.period)
    velocity_logger = LogVectorOutput(composer.GetOutputPort("velocity"), builder, config.period)
    visualizer = None
    if scene_graph is not None:
        from pydrake.systems.rendering import MultibodyPositionToGeometryPose

        to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(plant))
        builder.Connect(integrator.GetOutputPort("positions"), to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id()))
        if meshcat is not None:
            visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
            for k, X in enumerate(targets):
                if task_frames[k].base is not None:  # a relative target moves with its base
                    continue
                meshcat.SetObject(f"targets/{k}", Sphere(0.015), Rgba(0.9, 0.2, 0.2, 0.8))
                meshcat.SetTransform(f"targets/{k}", X)
    diagram = builder.Build()
    diagram.set_name(f"reach[{parsed}]")
    context = None
    for system in diagram.GetSystems():
        # pairs touching at the start belong to the model (Baxter's links)
        if isinstance(system, (CollisionAvoidance, CollisionDistanceLimit)):
            context = context or diagram.CreateDefaultContext()
            margin = system.clearance if isinstance(system, CollisionAvoidance) else system.d_min
            own = system.GetMyContextFromRoot(context)
            before = system.kept_pairs(own) if isinstance(system, CollisionDistanceLimit) else None
            system.ignore_pairs_within(own, margin)
            if before == 0:
                raise ReachError("min_distance: the model has no collision pair the commanded joints "
                                 "move (Drake leaves out the pairs of links joined to each other)")
            if before and system.kept_pairs(own) == 0:
                raise ReachError(f"min_distance {margin:g} m: every collision pair the commanded joints "
                                 f"move starts closer than that (taken as the model's own), so none "
                                 f"would be kept apart; give a smaller clearance")
    return Reach(diagram, robot, parsed, commanded, list(tasks), primitives, composer, integrator,
                 logger, config, meshcat, visualizer, frames, velocity_logger, task_frames)


def _task_key(frame, base) -> tuple:
    return frame.index(), None if base is None else base.index()


def _add_qp_composer(builder, robot: LoadedRobot, law: Law, primitives, integrator,
                     joints: CommandedJoints, v_max, config: ReachConfig):
    """The law under a `HierarchicalQPComposer` with the joint position limits above it (then, as
    configured, the collision distance, the Cartesian boxes and an acceleration limit), and v_max
    above them all."""
    plant, T = robot.plant, config.period
    limits = {"joint_limits": JointPositionLimit(plant, joints, T)}
    if config.min_distance is not None:
        if not 0 < config.min_distance <= MAX_MIN_DISTANCE_M:
            raise ReachError(f"min_distance must be in (0, {MAX_MIN_DISTANCE_M:g}] m, got "
                             f"{config.min_distance}")
        if not has_collision_geometry(plant):
            raise ReachError("min_distance needs collision geometry; the model has none Drake can use")
        limits["collision"] = CollisionDistanceLimit(plant, joints, T, d_min=config.min_distance,
                                                     influence=config.min_distance + 0.05)
    for frame, lower, upper in config.cartesian_limits:
        limits[f"box[{frame}]"] = CartesianPositionLimit(plant, joints, _frame(robot, frame), T,
                                                         lower=lower, upper=upper)
    if config.accel_limit is not None:
        limits["accel_limits"] = AccelerationLimit(len(joints), config.accel_limit, T)
    for limit in limits.values():
        builder.AddSystem(limit)
        if limit.HasInputPort("state"):
            builder.Connect(integrator.GetOutputPort("state"), limit.GetInputPort("state"))
        if limit.HasInputPort("query_object"):
            builder.Connect(robot.scene_graph.get_query_output_port(), limit.GetInputPort("query_object"))
    return add_qp_law(builder, law, primitives, limits, v_max=v_max, settle=config.settle)


def trajectory_measures(reach: Reach, q_samples: np.ndarray) -> dict:
    """Per sample (columns of q_samples, commanded joints): task position errors (m), task
    orientation errors (rad, the angle of R_WT·R_WFᵀ; NaN for a position-only task), mean κ_m,
    c_rom."""
    plant, joints = reach.plant, reach.joints
    context = plant.CreateDefaultContext()
    chains = []
    for frame in reach.task_frames:
        chain, _ = joints.chain_to(frame)
        chains.append(ChainKinematics(plant, frame, chain))
    lo, hi = joints.lower_limits(), joints.upper_limits()
    finite = np.isfinite(lo) & np.isfinite(hi)
    W = plant.world_frame()
    errors, angles, mom, c_rom = [], [], [], []
    rotations = [t.rotation() for t in reach.tasks]
    for q in q_samples.T:
        plant.SetPositions(context, reach.integrator.full_positions(q))
        poses = [plant.CalcRelativeTransform(context, W if t.base is None else t.base, t.frame)
                 for t in reach.task_frame_pairs]
        errors.append([float(np.linalg.norm(X.translation() - np.asarray(t.target, float)))
                       for X, t in zip(poses, reach.tasks, strict=True)])
        angles.append([math.nan if R is None else
                       float(np.linalg.norm(orientation_error(R, X.rotation())))
                       for X, R in zip(poses, rotations, strict=True)])
        # κ_m of the rows the chain can span: the translational ones below six joints (φ_kc's)
        mom.append(float(np.mean([manipulability(J if J.shape[1] >= 6 else J[3:])
                                  for J in (c.jacobian(context) for c in chains)])))
        c_rom.append(float(rom_potential(q[finite], lo[finite], hi[finite])) if finite.any() else 0.0)
    margin = np.minimum(q_samples - lo[:, None], hi[:, None] - q_samples)
    return {"errors": np.array(errors), "angles": np.array(angles), "mom": mom, "c_rom": c_rom,
            "min_limit_margin": float(np.min(margin))}


def run_reach(reach: Reach, record: bool = False) -> dict:
    """Run the reach for its configured duration; the plain data of the ``reach`` command.

    Keys: model, joints (names, the columns), law, tasks [{frame, target, error_m (final),
    errors_m (per sample); with an orientation also rpy (rad) and error_rad (final angle of
    R_WT·R_WFᵀ, rad)}], converged (every final error below the tolerances, no NaN), t (s),
    joint_speed (‖q̇‖ of the commanded joints per sample, rad/s), mom (mean κ_m of the task frames per
    sample), c_rom, min_limit_margin_rad (the smallest distance of any commanded joint to a limit
    over the run; metres for a prismatic joint), us_per_tick (wall time of the closed loop per
    control period, µs), q_final (the commanded joints' last positions), ticks, tolerance_m,
    notes (lines on what a primitive chose, e.g. φ_kc's translational κ_m on a 5-joint arm).
    """
    config = reach.config
    context = reach.context = reach.diagram.CreateDefaultContext()
    simulator = Simulator(reach.diagram, context)
    if record and reach.visualizer is not None:
        reach.visualizer.StartRecording(set_transforms_while_recording=False)
    ticks = int(round(config.duration / config.period))
    start = time.perf_counter()
    try:
        simulator.AdvanceTo(ticks * config.period)
    except QPFailedError as e:  # one line: which level failed, and when
        raise ReachError(str(e)) from None
    wall = time.perf_counter() - start
    log = reach.logger.FindLog(context)
    t, q = log.sample_times(), log.data()
    measures = trajectory_measures(reach, q)
    final = measures["errors"][-1]
    final_rad = measures["angles"][-1]
    oriented = [task.rpy is not None for task in reach.tasks]
    finite = bool(np.isfinite(q).all())
    speed = np.linalg.norm(reach.velocity_logger.FindLog(context).data(), axis=0)
    tasks = []
    for k, task in enumerate(reach.tasks):
        entry = {"frame": task.frame, "target": [float(x) for x in task.target],
                 "error_m": float(measures["errors"][-1, k]),
                 "errors_m": [float(x) for x in measures["errors"][:, k]]}
        if task.rpy is not None:
            entry["rpy"] = [float(x) for x in task.rpy]
            entry["error_rad"] = float(final_rad[k])
        tasks.append(entry)
    return {
        "model": str(reach.robot.path.name),
        "joints": reach.joints.names,
        "law": str(reach.law),
        "tasks": tasks,
        "converged": finite and bool(np.all(final < config.tolerance_m))
        and bool(np.all(final_rad[oriented] < config.tolerance_rad)),
        "t": [float(x) for x in t],
        "joint_speed": [float(x) for x in speed],
        "mom": measures["mom"],
        "c_rom": measures["c_rom"],
        "min_limit_margin_rad": measures["min_limit_margin"],
        "us_per_tick": 1e6 * wall / ticks,
        "q_final": [float(x) for x in q[:, -1]],
        "ticks": ticks,
        "tolerance_m": config.tolerance_m,
        # what a primitive chose that the law does not say (φ_kc's rows on a short arm)
        "notes": [note for p in reach.primitives.values() for note in getattr(p, "notes", [])],
    }
