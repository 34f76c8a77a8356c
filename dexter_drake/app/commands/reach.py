"""`dexter-drake reach`: run a control law on any robot model (URDF, SDFormat, MJCF), driving task
frames' origins to targets in the world frame (m), and optionally their rotations to RollPitchYaw
targets (rad), kinematic closed loop (a task A/B: frame A's pose in frame B); --law takes a law
string or a YAML law file (`dexter_drake.control.law.file`, whose targets add to --task);
reach.json, playback.html and reach.png in --out."""

from __future__ import annotations

import json
import logging
import math
import sys
from pathlib import Path

from dexter_drake.app.commands.common import (
    CommandError,
    check_output_dir,
    floats,
    output_dir,
    positive,
    write_all,
    write_json_atomically,
)

REACH_FILES = ("reach.json", "playback.html", "reach.png")  # what --out receives


def reach_tasks(specs: list[str]):
    """The --task FRAME=X,Y,Z[,R,P,Y] options as ReachTasks (targets in the world frame, m;
    R,P,Y: the frame's rotation in the world as Drake's RollPitchYaw, rad)."""
    from dexter_drake.control.loop.reach import ReachTask

    tasks = []
    for spec in specs:
        frame, sep, xyz = spec.rpartition("=")
        if not sep or not frame:
            raise CommandError(f"--task must be FRAME=X,Y,Z[,R,P,Y], got {spec!r}")
        target = floats(xyz, f"--task {frame}")
        if len(target) not in (3, 6):
            raise CommandError(f"--task {frame} needs three coordinates X,Y,Z and optionally three "
                               f"angles R,P,Y, got {len(target)} numbers")
        if frame in [t.frame for t in tasks]:
            raise CommandError(f"--task {frame} is given twice")
        tasks.append(ReachTask(frame, tuple(target[:3]), tuple(target[3:]) if len(target) == 6 else None))
    return tasks


def packages(specs: list[str]) -> dict[str, Path]:
    """The --package NAME=DIR options: package name → directory."""
    found = {}
    for spec in specs:
        name, sep, directory = spec.partition("=")
        if not sep or not name or not directory:
            raise CommandError(f"--package must be NAME=DIR, got {spec!r}")
        found[name] = Path(directory)
    return found


def run(args) -> None:
    from pydrake.geometry import SceneGraph

    from dexter_drake.app.report import print_reach
    from dexter_drake.control.loop.reach import MAX_MIN_DISTANCE_M, ReachConfig, build_reach, run_reach
    from dexter_drake.robots.loading import load_robot, parse_warning_summary

    positive(args, "duration")
    qp_only = [flag for flag, value in (("--accel-limit", args.accel_limit),
                                        ("--min-distance", args.min_distance)) if value is not None]
    if qp_only and args.composer != "qp":
        raise CommandError(f"{', '.join(qp_only)} needs --composer qp")
    for flag, value in (("--accel-limit", args.accel_limit), ("--min-distance", args.min_distance)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise CommandError(f"{flag} must be positive, got {value}")
    if args.min_distance is not None and args.min_distance > MAX_MIN_DISTANCE_M:
        raise CommandError(f"--min-distance must be at most {MAX_MIN_DISTANCE_M:g} m, got "
                           f"{args.min_distance:g}")
    if args.out:
        check_output_dir(args.out, REACH_FILES)  # before the run, which can take minutes
    tasks = reach_tasks(args.task)
    law = args.law
    if law is not None and law.strip().lower().endswith((".yaml", ".yml")):
        from dexter_drake.control.law.file import load_law_file
        from dexter_drake.control.loop.reach import law_file_tasks

        content = load_law_file(law)  # LawFileError (a DexterDrakeError): one line, exit 2
        law = content.law()
        tasks = law_file_tasks(content, tasks)
    if not tasks:
        raise CommandError("reach needs a --task FRAME=X,Y,Z (or a --law file with targets)")
    joints = [j.strip() for j in args.joints.split(",")] if args.joints else None
    q0 = floats(args.q0, "--q0") if args.q0 else None
    package_dirs = packages(args.package)
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)  # the parser's warnings are summarised in one line (above)
    loaded = []
    try:
        def build(meshcat=None):
            robot = load_robot(args.model, package_dirs, SceneGraph())
            loaded.append(robot)
            return build_reach(robot, tasks, law=law, joints=joints, q0=q0,
                               config=ReachConfig(duration=args.duration, composer=args.composer,
                                                  accel_limit=args.accel_limit,
                                                  min_distance=args.min_distance),
                               meshcat=meshcat)

        reach = build()  # every input checked before anything starts or is written
        if loaded[0].parse_warnings:  # dozens of lines on some models (Tiago, Romeo, PR2): one
            print(f"[reach] {parse_warning_summary(loaded[0].parse_warnings, Path(args.model).name)}",
                  file=sys.stderr, flush=True)
        meshcat = None
        if args.out:
            from dexter_drake.app.playback import start_meshcat

            meshcat = start_meshcat()
            reach = build(meshcat)
    finally:
        drake_log.setLevel(level)
    data = run_reach(reach, record=meshcat is not None)
    data["model"] = args.model
    written = []
    if args.out:
        from dexter_drake.app.playback import Recorder
        from dexter_drake.app.plots import reach_figure, save_atomically

        existed = Path(args.out).is_dir()
        out = output_dir(args.out, REACH_FILES)
        figure = reach_figure(data)
        written = write_all(out, {
            "reach.json": lambda path: write_json_atomically(data, path),
            "playback.html": lambda path: Recorder(meshcat, reach.visualizer).save(path),
            "reach.png": lambda path: save_atomically(figure, path)}, created=not existed)
    if args.json:
        print(json.dumps({k: v for k, v in data.items()
                          if k not in ("ticks", "tolerance_m")}, allow_nan=False))
        return
    print_reach(data, args.duration, reach.config.period)
    for path in written:
        print(f"wrote {path}")
