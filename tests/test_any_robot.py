"""The control basis on robot models nobody here wrote: Franka Panda, UR5 and Baxter.

Needs the optional extra ``[robots]`` (example-robot-data); skipped cleanly without it. All runs are
kinematic (`dexter_drake.control.loop.reach`: Euler-integrated joint velocities at T = 10 ms), a few seconds.
"""

from __future__ import annotations

import contextlib
import json

import numpy as np
import pytest
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from dexter_drake.app.cli import main
from dexter_drake.control import CommandedJoints, ManipulabilityController, prioritized_solve
from dexter_drake.control.fields.kinematics import ChainKinematics
from dexter_drake.control.fields.manipulability import manipulability, manipulability_gradient_from_jacobian
from dexter_drake.control.loop.reach import (
    ReachConfig,
    ReachTask,
    build_reach,
    default_joints,
    run_reach,
    trajectory_measures,
)
from dexter_drake.robots.loading import example_robot, example_robot_data_dir, load_robot

pytestmark = pytest.mark.skipif(example_robot_data_dir() is None,
                                reason="example-robot-data not installed (pip install -e '.[robots]')")

ROBOTS = ("panda", "ur5", "baxter")


def load(name: str, geometry: bool = False):
    path, packages, info = example_robot(name)
    return load_robot(path, packages, SceneGraph() if geometry else None), info


@pytest.fixture(scope="module")
def kinematic():
    """One geometry-free plant per robot (for differences and forward kinematics)."""
    return {name: load(name) for name in ROBOTS}


def middle_configurations(joints: CommandedJoints, count: int, seed: int, fraction: float = 0.6):
    """Uniform samples in the middle `fraction` of each joint's range."""
    lo, hi = joints.lower_limits(), joints.upper_limits()
    mid, half = (lo + hi) / 2, fraction * (hi - lo) / 2
    return np.random.default_rng(seed).uniform(mid - half, mid + half, (count, len(joints)))


def setup(robot, info):
    plant = robot.plant
    frames = [plant.GetFrameByName(f, robot.model) for f in info.end_frames]
    return plant, frames, CommandedJoints.of(plant, default_joints(plant, frames))


def reachable_tasks(robot, info, seed: int) -> list[ReachTask]:
    """Targets: the end frames' positions at a random configuration in the middle 60 %."""
    plant, frames, joints = setup(robot, info)
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context)
    q[joints.q] = middle_configurations(joints, 1, seed)[0]
    plant.SetPositions(context, q)
    return [ReachTask(f.name(), tuple(f.CalcPoseInWorld(context).translation())) for f in frames]


def central_difference(f, plant, context, positions, h=1e-6):
    q0 = plant.GetPositions(context).copy()
    out = []
    for k in positions:
        q = q0.copy()
        q[k] += h
        plant.SetPositions(context, q)
        f_plus = f()
        q[k] -= 2 * h
        plant.SetPositions(context, q)
        out.append((f_plus - f()) / (2 * h))
    plant.SetPositions(context, q0)
    return np.array(out)


@pytest.mark.parametrize("name", ROBOTS)
def test_hessian_and_manipulability_gradient_match_central_differences(kinematic, name):
    """Per end frame: ∂J/∂q and ∇κ_m in closed form vs central differences of Drake's J, ≤ 1e-6
    relative; and φ_kc's task row (the mean over Baxter's two grippers) vs differences of its value."""
    robot, info = kinematic[name]
    plant, frames, joints = setup(robot, info)
    context = plant.CreateDefaultContext()
    kc = ManipulabilityController(plant, joints, frames, gain=1.0)
    for q_c in middle_configurations(joints, 4, seed=3):
        q = plant.GetPositions(context)
        q[joints.q] = q_c
        plant.SetPositions(context, q)
        for frame in frames:
            chain, _ = joints.chain_to(frame)
            kin = ChainKinematics(plant, frame, chain)
            positions = [j.position_start() for j in chain]
            H = kin.hessian(context)
            H_fd = central_difference(lambda kin=kin: kin.jacobian(context), plant, context, positions)
            assert np.linalg.norm(H - H_fd) <= 1e-6 * np.linalg.norm(H)
            g = manipulability_gradient_from_jacobian(kin.jacobian(context))
            g_fd = central_difference(lambda kin=kin: manipulability(kin.jacobian(context)), plant,
                                      context, positions)
            assert np.linalg.norm(g - g_fd) <= 1e-6 * np.linalg.norm(g)
        gradient = kc.compute_task(context).jacobian[0]
        mean_fd = central_difference(lambda: np.mean(kc.frame_manipulability(context)), plant,
                                     context, joints.q)
        assert np.linalg.norm(gradient - mean_fd) <= 1e-6 * np.linalg.norm(gradient)


def step_and_check_priority(reach) -> tuple[int, int, float]:
    """Run tick by tick; at each tick where φ_pos has full rank and nothing saturates or is
    clamped, ‖J q̇ − J q̇_pos‖ / ‖e‖ of φ_pos, q̇_pos its own (damped) solution alone: the levels
    below it do not disturb it. Returns (ticks checked, ticks, worst relative residual)."""
    context = reach.diagram.CreateDefaultContext()
    simulator = Simulator(reach.diagram, context)
    pos, composer = reach.primitives["pos"], reach.composer
    T, ticks = reach.config.period, int(round(reach.config.duration / reach.config.period))
    checked, worst = 0, 0.0
    for k in range(ticks):
        simulator.AdvanceTo(k * T)
        J = pos.GetOutputPort("jacobian").Eval(pos.GetMyContextFromRoot(context))
        e = pos.GetOutputPort("error").Eval(pos.GetMyContextFromRoot(context))
        sub = composer.GetMyContextFromRoot(context)
        v = composer.GetOutputPort("velocity").Eval(sub)
        result = composer.GetOutputPort("diagnostics").Eval(sub)
        clamped = composer.GetOutputPort("clamped").Eval(sub)
        if result.ranks[0] == J.shape[0] and result.saturation == 1.0 and not clamped.any():
            checked += 1
            alone = prioritized_solve([(J, e)]).velocity  # J carries φ_pos's own damping
            worst = max(worst, float(np.linalg.norm(J @ (v - alone)) / np.linalg.norm(e)))
    return checked, ticks, worst


@pytest.mark.parametrize("name", ROBOTS)
def test_strict_priority_on_every_model(kinematic, name):
    """Under rom ◁ kc ◁ pos, J q̇ of φ_pos is φ_pos's own to 1e-9 at every full-rank unsaturated tick; the
    errors follow pos alone's course to the Euler integrator's O(T) (< 0.5 mm at T = 10 ms, and
    about half that at 5 ms on the Panda); κ_m ends higher on the redundant arms (Panda, Baxter)."""
    tasks = reachable_tasks(*kinematic[name], seed=5)
    # φ_kc at Dexter's gain 5: the O(T) course difference grows with the nullspace speed (on
    # Baxter 0.73 mm at reach's default 20; measured 2026-12-20).
    # φ_pos undamped by its error (lm_damping 0), so that its course is the plain one.
    config = ReachConfig(duration=4.0, kc_gain=5.0, lm_damping=0.0)
    law = build_reach(load(name)[0], tasks, "rom <| kc <| pos", config=config)
    checked, ticks, worst = step_and_check_priority(law)
    assert checked >= 0.9 * ticks
    assert worst <= 1e-9
    with_law = run_reach(build_reach(load(name)[0], tasks, "rom <| kc <| pos", config=config))
    alone = run_reach(build_reach(load(name)[0], tasks, "pos", config=config))
    for a, b in zip(with_law["tasks"], alone["tasks"], strict=True):
        assert np.max(np.abs(np.subtract(a["errors_m"], b["errors_m"]))) < 5e-4
        assert a["error_m"] < 1e-3 and b["error_m"] < 1e-3
    if name in ("panda", "baxter"):
        assert with_law["mom"][-1] > alone["mom"][-1]
    if name == "panda":
        def course_difference(period):
            runs = [run_reach(build_reach(load(name)[0], tasks, law,
                                          config=ReachConfig(duration=4.0, period=period, lm_damping=0.0)))
                    for law in ("rom <| kc <| pos", "pos")]
            return np.max(np.abs(np.subtract(runs[0]["tasks"][0]["errors_m"],
                                             runs[1]["tasks"][0]["errors_m"])))

        assert 1.5 < course_difference(0.01) / course_difference(0.005) < 2.5
    assert with_law["min_limit_margin_rad"] > 0 and alone["min_limit_margin_rad"] > 0


@pytest.mark.parametrize("name", ROBOTS)
def test_reachable_targets_converge_below_a_millimetre(kinematic, name):
    for seed in (11, 12):
        data = run_reach(build_reach(load(name)[0], reachable_tasks(*kinematic[name], seed=seed)))
        assert data["converged"], [t["error_m"] for t in data["tasks"]]
        assert max(t["error_m"] for t in data["tasks"]) < 1e-3
        assert data["min_limit_margin_rad"] >= 0


@pytest.mark.parametrize("name", ("panda", "ur5"))
def test_unreachable_target_ends_at_the_closest_point_within_the_limits(kinematic, name):
    """2 m out: not converged, finite, inside the limits, and at a constrained stationary point
    of the distance (free joints: zero gradient; joints at a limit: the gradient points past it),
    closer than the best of 2000 random configurations (Panda 1.131 m vs 1.225 m; UR5 1.174 vs
    1.252, measured)."""
    robot, info = kinematic[name]
    target = (2.0, 0.5, 0.6)
    reach = build_reach(load(name)[0], [ReachTask(info.end_frames[0], target)],
                        config=ReachConfig(duration=6.0))
    data = run_reach(reach)
    assert not data["converged"]
    assert np.isfinite(data["tasks"][0]["error_m"]) and np.all(np.isfinite(data["mom"]))
    assert data["min_limit_margin_rad"] >= 0
    # First-order optimality of min ½‖p − t‖² over the box of joint limits, at the final q.
    plant, frames, joints = setup(robot, info)
    context = plant.CreateDefaultContext()
    q_end = np.array(data["q_final"])
    plant.SetPositions(context, reach.integrator.full_positions(q_end))
    kin = ChainKinematics(plant, frames[0], joints.chain_to(frames[0])[0])
    r = kin.point(context) - np.array(target)
    g = kin.translational_jacobian(context).T @ r
    scale = np.linalg.norm(kin.translational_jacobian(context)) * np.linalg.norm(r)
    lo, hi = joints.lower_limits(), joints.upper_limits()
    at_lo, at_hi = q_end - lo < 0.05, hi - q_end < 0.05
    free = ~(at_lo | at_hi)
    # What remains (~1e-3 relative) is the radial component σ_min·‖r‖ of the straightening arm:
    # σ_min → 0 at full stretch, and the last 1e-3 rad of straightening is damped (pos_damping).
    assert np.all(np.abs(g[free]) <= 5e-3 * scale)
    assert np.all(g[at_lo] >= -1e-3 * scale) and np.all(g[at_hi] <= 1e-3 * scale)
    best = np.inf
    for q_c in middle_configurations(joints, 2000, seed=9, fraction=1.0):
        plant.SetPositions(context, reach.integrator.full_positions(q_c))
        best = min(best, float(np.linalg.norm(kin.point(context) - target)))
    assert data["tasks"][0]["error_m"] <= best


def test_obs_on_baxter_collision_shapes():
    """Baxter keeps box and cylinder collision shapes: R1's order rom ◁ kc ◁ pos ◁ obs converges,
    with the pairs its links already penetrate at the start ignored (`ignore_pairs_within`)."""
    robot, info = load("baxter", geometry=True)
    tasks = reachable_tasks(*load("baxter"), seed=11)
    data = run_reach(build_reach(robot, tasks, "rom <| kc <| pos <| obs"))
    assert data["converged"] and data["min_limit_margin_rad"] > 0


def test_reach_command_json_on_the_ur5_wrist_singularity(capsys, tmp_path):
    """UR5 from mid-range (all zeros: κ_m ≈ 1e-20, ∇κ_m ≈ 0) still converges; --json schema."""
    path, packages, _ = example_robot("ur5")
    package = f"example-robot-data={packages['example-robot-data']}"
    argv = ["reach", "--model", str(path), "--package", package, "--task", "tool0=0.3,0.3,0.4",
            "--duration", "4", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"model", "joints", "law", "tasks", "converged", "t", "mom", "c_rom",
                         "min_limit_margin_rad", "us_per_tick"}
    assert data["law"] == "rom <| kc <| pos" and len(data["joints"]) == 6
    assert data["mom"][0] < 1e-12 < data["mom"][-1]
    assert data["converged"] and data["tasks"][0]["error_m"] < 1e-3
    assert len(data["t"]) == len(data["mom"]) == len(data["c_rom"])
    out = tmp_path / "out"
    bad = [["--task", "tool0=0.3,0.3,0.4", "--task", "tool0=0.1,0.1,0.1"],  # a target given twice
           ["--task", "nowhere=0,0,1"], ["--task", "tool0=0,0,nan"],
           ["--task", "tool0=0,0,1", "--law", "vc <| pos"], ["--task", "tool0=0,0,1", "--joints", "elbow"],
           ["--task", "tool0=0,0,1", "--q0", "0,0,0,0,0,9"]]
    for extra in bad:
        code = main(["reach", "--model", str(path), "--package", package, *extra, "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and len(err.splitlines()) == 1, (extra, err)
        assert not out.exists()
    assert main(["reach", "--model", str(tmp_path / "none.urdf"), "--task", "a=0,0,1"]) == 2


def test_reach_command_with_the_limits_as_inequality_levels(capsys):
    """`reach --composer qp` (HierarchicalQPComposer: joint, acceleration and collision-distance
    limits above the law) converges where the default composer does; its options need it."""
    path, packages, _ = example_robot("panda")
    # With the package its collision meshes load: without them only the fingers' pair is left,
    # touching at the start, and --min-distance would keep nothing apart (refused).
    task = ["--task", "panda_hand=0.5,0.2,0.5", "--duration", "4", "--json",
            "--package", f"example-robot-data={packages['example-robot-data']}"]
    assert main(["reach", "--model", str(path), *task, "--composer", "qp", "--accel-limit", "20",
                 "--min-distance", "0.005"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["converged"] and data["tasks"][0]["error_m"] < 1e-3 and data["min_limit_margin_rad"] > 0
    for extra, message in ((["--min-distance", "0.01"], "needs --composer qp"),
                           (["--composer", "qp", "--accel-limit", "-1"], "--accel-limit must be positive"),
                           (["--composer", "lp"], "invalid choice")):
        with contextlib.suppress(SystemExit):  # argparse's choices exit through SystemExit(2)
            assert main(["reach", "--model", str(path), *task, *extra]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) <= 2, err


def test_pose_task_puts_orientation_below_position_and_reports_it(capsys):
    """--task FRAME=X,Y,Z,R,P,Y on the Panda: the default law gets φ_orient just below φ_pos (two
    levels); both converge; --json gives error_rad beside error_m and ‖q̇‖ per sample."""
    path, packages, _ = example_robot("panda")
    package = f"example-robot-data={packages['example-robot-data']}"
    argv = ["reach", "--model", str(path), "--package", package,
            "--task", "panda_hand_tcp=0.4,0.2,0.5,3.14159,0,0.3", "--duration", "4", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["law"] == "rom <| kc <| orient <| pos"
    task = data["tasks"][0]
    assert data["converged"] and task["error_m"] < 1e-3 and task["error_rad"] < 1e-3
    assert task["rpy"] == [3.14159, 0.0, 0.3]
    assert len(data["joint_speed"]) == len(data["t"]) and max(data["joint_speed"]) > 0.1
    for extra in (["--task", "panda_hand_tcp=0.4,0.2,0.5,1,2"],  # five numbers
                  ["--task", "panda_hand_tcp=0.4,0.2,0.5,0,0,0", "--law", "rom <| kc <| pos"]):
        assert main(["reach", "--model", str(path), "--package", package, *extra]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1, err


def test_named_instances_in_the_reach_law():
    """pos[F], orient[F], kc[F] build on task frame F (the composer's levels keep the keys);
    an instance of a frame with no task, or of a primitive that takes none, is one error."""
    from dexter_drake.control.loop.reach import ReachError

    tasks = [ReachTask("panda_hand_tcp", (0.4, 0.2, 0.5), (np.pi, 0.0, 0.3))]
    law = "rom <| kc[panda_link7] <| orient[panda_hand_tcp] <| pos[panda_hand_tcp]"
    reach = build_reach(load("panda")[0], tasks, law)
    assert reach.composer.level_names == ["pos[panda_hand_tcp]", "orient[panda_hand_tcp]",
                                          "kc[panda_link7]", "rom"]
    assert [f.name() for f in reach.primitives["kc[panda_link7]"].frames] == ["panda_link7"]
    for bad, message in (("rom <| pos[panda_link4]", "no --task for frame 'panda_link4'"),
                         ("rom[panda_hand_tcp] <| pos", "takes no instance"),
                         ("rom <| orient <| pos[panda_link4] <| pos", "no --task for frame"),
                         ("rom <| pos", "has no orient")):
        with pytest.raises(ReachError, match=message):
            build_reach(load("panda")[0], tasks, bad)


def test_the_arm_comes_to_rest_at_an_unreachable_target():
    """2 m out on the Panda: with `settle` (reach's default) the arm is at rest over the last
    second (‖q̇‖ < 0.01 rad/s, no reversal: step-to-step cosine > 0.9); without it, the plain
    stack reverses the joint velocity tick to tick (measured ‖q̇‖ up to 1.6 rad/s, cosine −0.996)."""
    task = [ReachTask("panda_hand_tcp", (2.0, 0.5, 0.6))]

    def last_second(settle: bool):
        data = run_reach(build_reach(load("panda")[0], task, config=ReachConfig(settle=settle)))
        t, speed = np.array(data["t"]), np.array(data["joint_speed"])
        return data, speed[t >= t[-1] - 1.0 - 1e-9]

    data, speed = last_second(True)
    assert speed.max() < 0.01 and not data["converged"]
    reach = build_reach(load("panda")[0], task)
    context = reach.diagram.CreateDefaultContext()
    Simulator(reach.diagram, context).AdvanceTo(6.0)
    v = reach.velocity_logger.FindLog(context).data()[:, -100:]
    cosine = np.sum(v[:, 1:] * v[:, :-1], axis=0) / (np.linalg.norm(v[:, 1:], axis=0)
                                                     * np.linalg.norm(v[:, :-1], axis=0))
    assert cosine.min() > 0.9
    _, plain = last_second(False)
    assert plain.max() > 0.1


def test_add_law_with_a_period_samples_the_law_for_a_continuous_plant():
    """A continuous kinematic plant (q̇ integrated by Drake's error-controlled integrator): with
    add_law(period=T) the law is evaluated only at the sample times kT (a zero-order hold),
    without it at the integrator's own stages; both reach the target."""
    from pydrake.all import AbstractValue, AffineSystem, ConstantValueSource, DiagramBuilder, Integrator
    from pydrake.math import RigidTransform

    from dexter_drake.control import PointTarget, PositionController, RangeOfMotionController
    from dexter_drake.control.law.language import parse_law
    from dexter_drake.control.law.wiring import add_law

    def run(period):
        plant = load("panda")[0].plant
        joints = CommandedJoints.of(plant, [f"panda_joint{i}" for i in range(1, 8)])
        q0 = plant.GetPositions(plant.CreateDefaultContext())
        q0[joints.q] = (joints.lower_limits() + joints.upper_limits()) / 2
        builder = DiagramBuilder()
        q = builder.AddSystem(Integrator(len(joints)))  # q̇ = u, continuous
        nq, nv = plant.num_positions(), plant.num_velocities()
        D = np.zeros((nq + nv, len(joints)))
        D[joints.q, np.arange(len(joints))] = 1.0
        y0 = np.concatenate([np.where(np.isin(np.arange(nq), joints.q), 0.0, q0), np.zeros(nv)])
        state = builder.AddSystem(AffineSystem(D=D, y0=y0))  # [q_full; 0] from the joints' q
        builder.Connect(q.get_output_port(), state.get_input_port())
        pos = PositionController(plant, joints, [PointTarget(plant.GetFrameByName("panda_hand_tcp"))])
        primitives = {"pos": pos, "rom": RangeOfMotionController(plant, joints)}
        for primitive in primitives.values():
            builder.AddSystem(primitive)
            builder.Connect(state.get_output_port(), primitive.GetInputPort("state"))
        target = builder.AddSystem(ConstantValueSource(AbstractValue.Make([RigidTransform([0.4, 0.2, 0.5])])))
        builder.Connect(target.get_output_port(), pos.GetInputPort("reference"))
        law = add_law(builder, parse_law("rom <| pos"), primitives, period=period)
        builder.Connect(law.velocity_output, q.get_input_port())
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        q.set_integral_value(q.GetMyContextFromRoot(context), q0[joints.q])
        solves = []
        solve = law.solve
        law.solve = lambda c: solves.append(c.get_time()) or solve(c)
        Simulator(diagram, context).AdvanceTo(2.0)
        distance = pos.GetOutputPort("value").Eval(pos.GetMyContextFromRoot(context))
        ticks = np.array(solves) / 0.01
        return law, np.abs(ticks - np.round(ticks)).max(), distance

    held, off_sample, distance = run(0.01)
    assert held.hold is not None and held.hold.period() == 0.01
    assert off_sample < 1e-9 and distance < 5e-3
    live, off_sample, live_distance = run(None)
    assert live.hold is None and off_sample > 1e-3 and live_distance < 5e-3
    with pytest.raises(ValueError, match="period must be positive"):
        run(0.0)


def nullspace_gradient(reach, q_commanded) -> float:
    """‖N ∇κ_m‖ / ‖∇κ_m‖ at the commanded positions: how much of κ_m's gradient the position
    task leaves free (N the projector onto its Jacobian's nullspace)."""
    plant = reach.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, reach.integrator.full_positions(np.asarray(q_commanded)))
    pos, kc = reach.primitives["pos"], reach.primitives["kc"]
    pos.set_references([RigidTransform(np.asarray(t.target)) for t in reach.tasks])
    J, g = pos.compute_task(context).jacobian, kc.compute_task(context).jacobian[0]
    N = np.eye(len(g)) - np.linalg.pinv(J) @ J
    return float(np.linalg.norm(N @ g) / np.linalg.norm(g))


@pytest.mark.parametrize("name", ("ur5", "panda"))
def test_the_conditioning_acts_where_the_nullspace_allows(kinematic, name):
    """reach's default law ends with κ_m at least 1 % above φ_pos alone's on seeded reachable
    targets (issue 18's target), unless φ_pos alone already ends where the nullspace holds no
    κ_m gradient (then there is nothing to gain)."""
    ratios = []
    for seed in (1, 2, 3):
        tasks = reachable_tasks(*kinematic[name], seed=seed)
        alone = build_reach(load(name)[0], tasks, "pos")
        runs = [run_reach(build_reach(load(name)[0], tasks)), run_reach(alone)]
        assert runs[0]["converged"] and runs[1]["converged"]
        if nullspace_gradient(build_reach(load(name)[0], tasks), runs[1]["q_final"]) < 1e-3:
            continue
        ratios.append(runs[0]["mom"][-1] / runs[1]["mom"][-1])
    assert len(ratios) >= 2 and min(ratios) >= 1.01, ratios


def conflict_run(seed: int, composer: str, duration: float = 8.0, lm_damping: float | None = None):
    """Baxter's left gripper held on its target (its start) above its elbow asked 1 m away (a
    seeded direction), from a seeded start in the middle 60 % of the joint ranges: per sample the
    gripper's error (m), ‖q̇‖ (rad/s) and the step-to-step cosine of q̇."""
    robot, _ = load("baxter")
    plant = robot.plant
    gripper, elbow = plant.GetFrameByName("left_gripper"), plant.GetFrameByName("left_lower_elbow")
    joints = CommandedJoints.of(plant, default_joints(plant, [gripper]))
    q0 = middle_configurations(joints, 1, seed)[0]
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context)
    q[joints.q] = q0
    plant.SetPositions(context, q)
    away = np.random.default_rng(seed).normal(size=3)
    tasks = [ReachTask("left_gripper", tuple(gripper.CalcPoseInWorld(context).translation())),
             ReachTask("left_lower_elbow", tuple(elbow.CalcPoseInWorld(context).translation()
                                                 + away / np.linalg.norm(away)))]
    reach = build_reach(robot, tasks, "pos[left_lower_elbow] <| pos[left_gripper]", joints=joints.names,
                        q0=q0, config=ReachConfig(duration=duration, composer=composer,
                                                  lm_damping=ReachConfig.lm_damping
                                                  if lm_damping is None else lm_damping))
    diagram_context = reach.diagram.CreateDefaultContext()
    Simulator(reach.diagram, diagram_context).AdvanceTo(duration)
    v = reach.velocity_logger.FindLog(diagram_context).data()
    measures = trajectory_measures(reach, reach.logger.FindLog(diagram_context).data())
    speed = np.linalg.norm(v, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(v[:, 1:] * v[:, :-1], axis=0) / (speed[1:] * speed[:-1])
    return measures["errors"][:, 0], speed, np.nan_to_num(cosine, nan=1.0)


@pytest.mark.parametrize("seed", range(5))
def test_conflict_the_lower_task_stops_without_chatter_and_the_higher_holds(seed):
    """Gripper on its target (higher) vs elbow 1 m away (lower), under the QP composer (joint
    limits as inequality levels): the velocity dies out without reversing (step-to-step cosine
    > −0.5 at every tick; ‖q̇‖ < 0.01 rad/s over the last second) and the gripper's error over
    the last second stays below 1e-6 m. The transient drift while the elbow moves (Euler's
    O(T²‖q̇‖²), corrected at φ_pos's gain) is measured in docs/benchmarks.md, not bounded here.
    φ_pos undamped by its error (lm_damping 0): with it (reach's default, λ = 1) the elbow's level,
    its error never small, creeps toward its closest point (below)."""
    error, speed, cosine = conflict_run(seed, "qp", lm_damping=0.0)
    last = slice(-100, None)
    assert error[last].max() < 1e-6
    assert speed[last].max() < 0.01
    assert cosine.min() > -0.5


def test_conflict_with_the_error_scaled_damping_decays_without_chatter():
    """reach's default λ = 1 in the conflict of seed 0: the unreachable elbow's level is damped by
    its own large error, so the arm creeps (‖q̇‖ falls by ≈ 22 % a second, measured 2026-12-25)
    instead of stopping within 8 s; it never reverses and the gripper holds."""
    error, speed, cosine = conflict_run(0, "qp")
    assert error[-100:].max() < 1e-6
    assert cosine.min() > -0.5
    per_second = speed[100::100]
    assert np.all(np.diff(per_second[2:]) < 0) and per_second[-1] < 0.1 * per_second[0]

