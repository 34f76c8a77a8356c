"""The ``dexter-drake`` command line: the argument parser and the dispatch to the command modules.

Parsing imports nothing heavy; the command that runs is imported only then, from
``dexter_drake.app.commands`` (one module per command, each with ``run(args)``). Every command
prints its results; bad input (a missing or malformed scenario, model or image, a value out of
range) is one line on stderr naming the problem and exit code 2. Ctrl-C, SIGTERM or SIGHUP stop a
run within a second with one line on stderr and exit code 128 + the signal (130, 143, 129): the
pending trials are cancelled and the workers stopped, staging folders removed, and `sweep` and
`fusion` keep the trials that finished in --out.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import re
import signal
import sys

from dexter_drake import __version__
from dexter_drake.app.commands.common import (
    EXIT_BAD_INPUT,
    interrupted_by,
    interrupted_exit_code,
    stop_signals_interrupt,
    was_stopped,
)
from dexter_drake.errors import DexterDrakeError

# Each command's module under dexter_drake.app.commands, imported when the command runs.
COMMANDS = {name: f"dexter_drake.app.commands.{name}" for name in (
    "hold", "inspect", "read", "diagram", "table1", "fig2", "fig5", "fig4", "fig10", "sweep", "fusion",
    "fig6", "reach")}


class _OneLineParser(argparse.ArgumentParser):
    """A usage error is one line on stderr (no usage block) and exit code 2."""

    def error(self, message: str):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


# A dask.distributed scheduler address: [tcp|tls|ws|wss|ucx://]HOST:PORT (HOST a name, an IPv4
# address or a bracketed IPv6 address), or inproc://NAME.
_SCHEDULER_ADDRESS = re.compile(
    r"(?:(?:tcp|tls|ws|wss|ucx)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]{1,5})"
    r"|inproc://\S+")


def scheduler_address(text: str) -> str:
    """--scheduler: a dask scheduler address (`_SCHEDULER_ADDRESS`), checked when the arguments are
    parsed, before any trial is planned (dask itself would raise only when connecting)."""
    match = _SCHEDULER_ADDRESS.fullmatch(text)
    if match is None or (match["port"] is not None and not 0 < int(match["port"]) < 65536):
        raise argparse.ArgumentTypeError(f"not a dask scheduler address (HOST:PORT or "
                                         f"tcp://HOST:PORT): {text!r}")
    return text


def nonempty(text: str) -> str:
    """A text option that may not be empty (an empty --pattern would silently mean the default)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return text


def text_list(text: str) -> str:
    """A comma-separated list option (A,B,C) with no empty item: '' or 'A,,B' is a typo, not a
    request for the default list."""
    if not all(item.strip() for item in text.split(",")):
        raise argparse.ArgumentTypeError(f"must be comma-separated non-empty texts, got {text!r}")
    return text


def _batch_arguments(parser, name: str, trials: int, json_help: str) -> None:
    """--trials, --seed, --jobs, --scheduler, --json, --out of a batch command."""
    parser.add_argument("--trials", type=int, default=trials, help=f"seeded trials (default {trials})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first trial (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--scheduler", metavar="ADDRESS", type=scheduler_address,
                        help="dask.distributed scheduler to run trials on")
    parser.add_argument("--json", action="store_true", help=json_help)
    parser.add_argument("--out", metavar="DIR", help=f"folder for {name}.png and {name}.json")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command's arguments; ``args.command`` names the command (``COMMANDS``)."""
    parser = _OneLineParser(
        prog="dexter-drake",
        description="Hart & Grupen's conditioning-based control of Dexter, simulated in Drake.",
    )
    parser.add_argument("--version", action="version", version=f"dexter-drake {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    hold = sub.add_parser("hold", help="build Dexter, hold a posture, print the model and kappa_m")
    hold.add_argument("--scenario", metavar="FILE", help="scenario YAML, or the name of a shipped one "
                      "(default, one_handed, yawed_box; default: built-in)")
    hold.add_argument("--duration", type=float, default=3.0, help="simulated seconds (default 3)")
    hold.add_argument("--json", action="store_true", help="print the report as JSON")

    inspect = sub.add_parser(
        "inspect", help="the inspection task: localize, grasp, condition, read the barcode")
    inspect.add_argument("--pattern", default=None, type=nonempty,
                         help="any Code 39 text of up to 8 characters, or one of the paper's nine "
                              "patterns (default: the scenario's barcode, else ROBOT)")
    inspect.add_argument("--scenario", metavar="FILE",
                         help="scenario YAML or a shipped one's name (as for hold); --seed draws the "
                              "box pose it leaves open")
    inspect.add_argument("--candidates", metavar="A,B,C", type=text_list,
                         help="Code 39 texts to classify among (default: the pattern's paper class)")
    inspect.add_argument("--seed", type=int, default=None,
                         help="sensor noise seed and, when given, the box pose drawn from the stated "
                              "workspace (default: the scenario's seed, else 0, the box near the "
                              "table's middle)")
    inspect.add_argument("--out", default="inspection", metavar="DIR", help="output folder")
    inspect.add_argument("--no-playback", action="store_true", help="skip the Meshcat recording")

    read = sub.add_parser("read", help="find, classify and decode the barcode in an image file")
    read.add_argument("image", metavar="IMAGE", nargs="+",
                      help="image files (PNG, JPEG, ...): one block of output, or JSON object, each")
    read.add_argument("--candidates", metavar="A,B,C",
                      help="Code 39 texts (any length, full ASCII, may start with '-') or paper "
                      "pattern names to classify among")
    read.add_argument("--json", action="store_true", help="print the reading as JSON")
    read.add_argument("--all", action="store_true",
                      help='read every symbol in each image (JSON "symbols": [...]); the default '
                      "output stays the best one")
    read.add_argument("--full-ascii", action="store_true",
                      help='also read each decoded text as extended (full-ASCII) Code 39: JSON '
                      '"decoded_full_ascii" ("+A" is "a"), "decoded" stays the symbol characters')

    diagram = sub.add_parser("diagram", help="write the graphviz diagram of a control law, on "
                             "Dexter or (--model) on any robot")
    diagram.add_argument("--law", required=True,
                         help='a law such as "rom <| kc <| pos <| obs", or R1, R2, R3, cg')
    diagram.add_argument("--out", default="diagrams", metavar="DIR", help="output directory")
    diagram.add_argument("--name", help="file stem (default: the law's controller names)")
    diagram.add_argument("--model", metavar="FILE",
                         help="draw the law on this robot model (URDF, SDFormat, MJCF) as reach runs "
                         "it, instead of on Dexter's station")
    diagram.add_argument("--package", action="append", default=[], metavar="NAME=DIR",
                         help="with --model: a package:// name and its directory (repeatable)")
    diagram.add_argument("--task", action="append", default=[], metavar="FRAME=X,Y,Z[,R,P,Y]",
                         help="with --model: a task frame as in reach (default: the frames the "
                         "law's pos[FRAME], pose[FRAME], orient[FRAME] name)")
    diagram.add_argument("--joints", metavar="J1,J2,...",
                         help="with --model: commanded joints (default: root to the task frames)")
    table = sub.add_parser("table1", help="Table I: pixels per period on rendered images and the MoL")
    table.add_argument("--json", action="store_true", help="print the table as JSON")
    figure = sub.add_parser("fig2", help="Fig. 2: the 2-D localizability field with error ellipses (PNG)")
    figure.add_argument("--out", metavar="DIR", required=True, help="folder for fig2.png")
    f5 = sub.add_parser("fig5", help="Fig. 5: kappa_m of both arms under phi_cg over seeded trials")
    f5.add_argument("--trials", type=int, default=6, help="number of seeded box poses (default 6)")
    f5.add_argument("--seed", type=int, default=0, help="seed of the box poses (default 0)")
    f5.add_argument("--out", metavar="DIR", help="write fig5.png and fig5.json into DIR")
    f5.add_argument("--json", action="store_true", help="print the trials as JSON")
    f5.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    f5.add_argument("--scheduler", metavar="ADDRESS", type=scheduler_address,
                    help="run the trials on this dask scheduler")
    f5.add_argument("--duration", type=float, default=6.0, help="seconds of phi_cg (default 6)")
    f4 = sub.add_parser("fig4", help="Fig. 4(c, d): top-down arm and box trajectories of two trials")
    f4.add_argument("--out", metavar="DIR", required=True, help="folder for fig4.png")
    f4.add_argument("--seed", type=int, default=0, help="seed of the box poses (default 0)")
    f4.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    f4.add_argument("--duration", type=float, default=6.0, help="seconds of phi_cg (default 6)")
    f10 = sub.add_parser("fig10", help="Fig. 10: classification error per class at the three stages")
    _batch_arguments(f10, "fig10", trials=10, json_help="print the report as JSON")
    sw = sub.add_parser("sweep", help="the whole inspection over seeded placements: success rates, "
                                      "failure reasons, a success map")
    sw.add_argument("--trials", type=int, default=50, help="seeded trials (default 50)")
    sw.add_argument("--seed", type=int, default=0, help="seed of the placements and patterns (default 0)")
    sw.add_argument("--jobs", type=int, default=None, help="worker processes (default 2)")
    sw.add_argument("--scheduler", metavar="ADDRESS", type=scheduler_address,
                        help="dask.distributed scheduler to run trials on")
    sw.add_argument("--region", choices=("reachable", "required"), default="reachable",
                    help="draw placements from the stated workspace (default: the required region "
                         "less the poses out of the arms' reach) or the whole required region")
    sw.add_argument("--json", action="store_true", help="print the trials and summary as JSON")
    sw.add_argument("--out", metavar="DIR", help="write sweep.json, sweep_map.png, failure_reasons.md")
    sw.add_argument("--resume", action="store_true",
                    help="continue the interrupted sweep whose partial file is in --out (same "
                         "--trials, --seed, --region and code)")
    fu = sub.add_parser("fusion", help="Kalman fusion of eyes and hands over seeded inspections (Sec. VII)")
    _batch_arguments(fu, "fusion", trials=20, json_help="print the report as JSON (without per-sample logs)")
    f6 = sub.add_parser("fig6", help="Fig. 6: MoL under phi_R3 <| phi_wc, one- and two-handed")
    f6.add_argument("--json", action="store_true", help="print the report as JSON")
    f6.add_argument("--out", metavar="DIR", help="folder for fig6.png and fig6.json")
    reach = sub.add_parser("reach", help="run a control law on any robot model (URDF/SDFormat): "
                           "task frames to targets, kinematic closed loop")
    reach.add_argument("--model", required=True, metavar="FILE", help="URDF, SDFormat or MJCF file")
    reach.add_argument("--package", action="append", default=[], metavar="NAME=DIR",
                       help="a package:// name and its directory (repeatable)")
    reach.add_argument("--task", action="append", default=[], metavar="FRAME=X,Y,Z[,R,P,Y]",
                       help="drive FRAME's origin to (X,Y,Z) in the world, m, and with R,P,Y its "
                       "rotation in the world to RollPitchYaw(R,P,Y), rad; FRAME A/B: A's pose in "
                       "frame B (repeatable; needed unless the --law file gives targets)")
    reach.add_argument("--law", default=None,
                       help='control law, e.g. "rom <| kc(gain=10) <| orient[FRAME] <| pos[FRAME]" '
                       '(default "rom <| kc <| pos", with a task orientation "rom <| kc <| orient '
                       '<| pos"), or a YAML law file (FILE.yaml: levels with frames, targets, '
                       'parameters)')
    reach.add_argument("--joints", metavar="J1,J2,...",
                       help="commanded joints (default: every joint from the root to the task frames)")
    reach.add_argument("--q0", metavar="V1,V2,...", help="initial positions of the commanded joints "
                       "(default: the middle of each joint's range)")
    reach.add_argument("--duration", type=float, default=6.0, help="seconds (default 6)")
    reach.add_argument("--composer", choices=("nullspace", "qp"), default="nullspace",
                       help="nullspace: strict priority, joints clamped at their limits (default); "
                       "qp: the limits as inequality levels above the law (HierarchicalQPComposer)")
    reach.add_argument("--accel-limit", type=float, metavar="RAD_S2",
                       help="with --composer qp: a joint acceleration limit, rad/s²")
    reach.add_argument("--min-distance", type=float, metavar="M",
                       help="with --composer qp: keep the model's collision pairs at least M apart")
    reach.add_argument("--json", action="store_true", help="print the result as one JSON document")
    reach.add_argument("--out", metavar="DIR", help="write reach.json, playback.html and reach.png")
    return parser


VALUE_OPTIONS_STARTING_WITH_DASH = ("--candidates",)  # a Code 39 text may start with "-"


def _joined_option_values(argv: list[str]) -> list[str]:
    """`argv` with `--candidates VALUE` written `--candidates=VALUE`, so that a value starting
    with "-" is not taken for an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in VALUE_OPTIONS_STARTING_WITH_DASH and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    """Parse `argv` (default: sys.argv[1:]), run the command; its exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(_joined_option_values(sys.argv[1:] if argv is None else argv))
    except SystemExit as e:  # --help, --version (0) or a usage error (2), already printed
        return int(e.code or 0)
    with stop_signals_interrupt():
        try:
            command = importlib.import_module(COMMANDS[args.command])
            code = command.run(args)
            sys.stdout.flush()
        except BrokenPipeError:  # `dexter-drake table1 | head`: the reader left; end quietly
            _silence_stdout()
            code = EXIT_BROKEN_PIPE
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM; sweep and fusion say what they kept
            code = _interrupted(args.command)
        except DexterDrakeError as e:
            if not was_stopped():
                print(f"dexter-drake {args.command}: error: {e}", file=sys.stderr)
                return EXIT_BAD_INPUT
            code = _interrupted(args.command)  # a worker killed by the same SIGTERM as this process
    if code and code > 128 and argv is None:
        _exit_now(code)
    return code or 0


# The shell's code for a command whose output pipe closed (128 + SIGPIPE). SIGPIPE itself stays
# ignored, as Python sets it: its default action would kill this process the moment a worker's
# pipe broke (a worker stopped by SIGTERM or killed for memory), before it could say so.
EXIT_BROKEN_PIPE = 141


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush does not fail again."""
    import os

    with contextlib.suppress(OSError, ValueError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def _exit_now(code: int) -> None:
    """End the process with `code` at once, as a stopped run should: its files are closed and its
    workers stopped, the exit handlers and finalizers run, and only the interpreter's teardown of
    the loaded libraries (pydrake's, ~1 s) is skipped."""
    import atexit
    import gc
    import os

    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    atexit._run_exitfuncs()  # the pool's threads joined, temporary folders removed
    if "multiprocessing.queues" in sys.modules:  # a process pool ran: its queues finalized, their
        gc.collect()  # semaphores released, not reported leaked (0.3-0.4 s of a big heap: not else)
    os._exit(code)


def _interrupted(command: str) -> int:
    """The one line of a run stopped before it finished (its workers are stopped, its staging
    folders removed, nothing half-written), and its exit code: 130 for Ctrl-C, 143 for SIGTERM."""
    with _sigint_ignored():  # a second Ctrl-C now would only cut this line short
        print(f"dexter-drake {command}: interrupted{interrupted_by()}: stopped before it finished, "
              f"nothing written", file=sys.stderr, flush=True)
    return interrupted_exit_code()


@contextlib.contextmanager
def _sigint_ignored():
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


if __name__ == "__main__":
    sys.exit(main())
