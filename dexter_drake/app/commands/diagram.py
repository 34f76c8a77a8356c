"""`dexter-drake diagram`: write the graphviz diagram of a control law into --out and print the
paths written: on Dexter's station (a law string or one of the named laws R1, R2, R3, cg), or with
--model on any robot, as `reach` would run it (the law's primitives, composer and integrator)."""

from __future__ import annotations

import sys

from dexter_drake.app.commands.common import CommandError, file_stem, output_dir


def any_robot_graphviz(args, law):
    """The Graphviz text of `law` built by `reach` on --model (tasks from --task, else one at the
    origin for each frame the law's instances name: a diagram needs no real targets)."""
    from pydrake.geometry import SceneGraph

    from dexter_drake.app.commands.reach import packages, reach_tasks
    from dexter_drake.app.diagrams import deterministic_graphviz
    from dexter_drake.control.law.language import split_instance
    from dexter_drake.control.loop.reach import ReachTask, build_reach
    from dexter_drake.robots.loading import load_robot

    tasks = reach_tasks(args.task)
    given = {t.frame for t in tasks}
    for key in law.names:
        base, frame = split_instance(key)
        if frame is not None and base in ("pos", "pose", "orient") and frame not in given:
            oriented = base in ("pose", "orient")
            tasks.append(ReachTask(frame, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0) if oriented else None))
            given.add(frame)
    if not tasks:
        raise CommandError("diagram --model needs a --task FRAME=X,Y,Z, or a law that names its "
                           "frames (pos[FRAME])")
    joints = [j.strip() for j in args.joints.split(",")] if args.joints else None
    robot = load_robot(args.model, packages(args.package), SceneGraph())
    return deterministic_graphviz(build_reach(robot, tasks, law=law, joints=joints).diagram)


def run(args) -> None:
    from dexter_drake.app.diagrams import graphviz_available, law_file_stem, write_law_diagram
    from dexter_drake.control.law.language import LAWS, parse_law

    if args.name is not None:
        file_stem(args.name, "--name")  # nothing is written outside --out
    law = LAWS[args.law] if args.law in LAWS else parse_law(args.law)
    robot_only = [flag for flag, value in (("--task", args.task), ("--package", args.package),
                                           ("--joints", args.joints)) if value]
    if robot_only and not args.model:
        raise CommandError(f"{', '.join(robot_only)} needs --model")
    text = any_robot_graphviz(args, law) if args.model else None  # every input checked first
    stem = args.name or law_file_stem(law)
    out = output_dir(args.out, (f"{stem}.dot", f"{stem}.svg"))
    for path in write_law_diagram(law, out, stem, text=text):
        print(path)
    if not graphviz_available():
        print("graphviz's dot is not on PATH: wrote the .dot only (install graphviz, e.g. "
              "apt-get install graphviz, for the .svg)", file=sys.stderr)
