"""`dexter-drake sweep`: the whole inspection over seeded placements; the trial table, success
rates and failure reasons, or the trials and summary as JSON; sweep.json, sweep_map.png and
failure_reasons.md in --out.

While it runs, --out holds the lock of `common.out_lock` and sweep.partial.jsonl: a header line
``{"sweep": {"seed", "trials", "region", "code"}}`` (the arguments that fix the trials and
`cache.code_fingerprint`), then one row per finished trial. The file is removed when the report
is written. A run that stops early (Ctrl-C, a kill) leaves it; ``--resume`` runs only the trials
missing from it and gives the report the whole run would have given; a run without ``--resume``
refuses to start over it, so no finished trial is ever deleted by a sweep.
"""

from __future__ import annotations

import contextlib
import json
import os
import shlex
import sys
from pathlib import Path

from dexter_drake.app.commands.common import (
    CommandError,
    interrupted_by,
    interrupted_exit_code,
    out_lock,
    output_dir,
    positive,
    seed_of,
    write_all,
    write_json_atomically,
)


def write_sweep(data: dict, out: Path) -> list[Path]:
    """sweep.json, sweep_map.png (held / not per placement) and failure_reasons.md in `out`."""
    from dexter_drake.app.plots import map_bounds, map_yaws, save_atomically, success_map_figure
    from dexter_drake.app.report import failure_table
    from dexter_drake.dexter.workspace import out_of_reach_map

    summary = data["summary"]
    title = f"sweep seed {data['seed']}, held {100 * summary['held_rate']:.0f} %"
    workspace = summary["workspace"]
    reach_maps = [out_of_reach_map(yaw, *map_bounds(workspace))
                  for yaw in map_yaws(data["trials"], workspace)]
    figure = success_map_figure(data["trials"], workspace, title, reach_maps=reach_maps)
    return write_all(out, {
        "sweep.json": lambda path: write_json_atomically({"trials": data["trials"], "summary": summary},
                                                         path),
        "sweep_map.png": lambda path: save_atomically(figure, path),
        "failure_reasons.md": lambda path: path.write_text(failure_table(summary))})


SWEEP_FILES = ("sweep.json", "sweep_map.png", "failure_reasons.md")  # what `write_sweep` writes


PARTIAL_NAME = "sweep.partial.jsonl"
# The largest partial file `--resume` reads: a row is about a kilobyte, and MAX_TRIALS rows are ten
# megabytes; a larger file is not a sweep's.
PARTIAL_LIMIT = 64 << 20


def partial_header(seed: int, trials: int, region: str) -> dict:
    """The partial file's first line: what fixes the sweep's trials, and the code that runs them."""
    from dexter_drake.cache import code_fingerprint

    return {"sweep": {"seed": seed, "trials": trials, "region": region, "code": code_fingerprint()}}


def read_partial(path: Path) -> tuple[dict | None, list[dict]]:
    """The header (None when the first line is not one) and the rows of the partial file `path`,
    row k on line k + 2.

    A last line cut short (the run was killed while writing it) is dropped; any other line that
    is not a sweep row, every field checked (`experiments.sweep.check_row`), is a CommandError
    naming its line number and field."""
    from dexter_drake.experiments.sweep import check_row
    from dexter_drake.files import read_text

    try:
        lines = read_text(path, limit=PARTIAL_LIMIT, what="partial file").splitlines(keepends=True)
    except OSError as e:
        raise CommandError(f"cannot read {path}: {e.strerror or e}") from None
    if not lines:
        return None, []
    try:
        header = json.loads(lines[0])
        header = header if isinstance(header, dict) and isinstance(header.get("sweep"), dict) else None
    except ValueError:
        header = None
    rows = []
    for k, line in enumerate(lines[1:], start=2):
        try:
            row = json.loads(line)
        except ValueError:
            if k == len(lines) and not line.endswith("\n"):
                break  # a write cut short
            raise CommandError(f"{path} is damaged at line {k} (not JSON); delete it to start the "
                               f"sweep again") from None
        try:
            rows.append(check_row(row))
        except ValueError as e:
            raise CommandError(f"{path} is damaged at line {k} ({e}); delete it to start the sweep "
                               f"again") from None
    return header, rows


def resumed_rows(rows: list[dict], seed: int, trials: int, path: Path) -> dict[int, dict]:
    """The rows of the partial file `path` by trial index, or CommandError naming the line of
    one whose seed is no trial of this sweep or that repeats a trial."""
    done: dict[int, dict] = {}
    for k, row in enumerate(rows, start=2):
        i = row["seed"] - 1000 * seed
        if not 0 <= i < trials or i in done:
            what = "repeats trial" if i in done else "is no trial of this sweep: seed"
            raise CommandError(f"{path} is damaged at line {k} (it {what} {row['seed']}); delete it to "
                               f"start the sweep again")
        done[i] = row
    return done


def _describe(header: dict | None) -> str:
    if header is None:
        return "a sweep of unknown arguments"
    h = header["sweep"]
    return f"seed {h.get('seed')}, {h.get('trials')} trials, region {h.get('region')}"


def _difference(found: dict | None, wanted: dict) -> str | None:
    """What makes the partial file's header `found` another sweep than `wanted`, or None."""
    if found is None:
        return "it has no sweep header (written by other code)"
    f, w = found["sweep"], wanted["sweep"]
    for key in ("seed", "trials", "region"):
        if f.get(key) != w[key]:
            return f"it is the partial file of another sweep ({_describe(found)})"
    if f.get("code") != w["code"]:
        return ("it was written by other code (the package, its models or the renderer's and "
                "decoders' versions have changed since)")
    return None


def _resume_command(args, out: Path) -> str:
    words = ["dexter-drake", "sweep", "--trials", str(args.trials), "--seed", str(args.seed),
             "--region", args.region]
    if args.scheduler is not None:
        words += ["--scheduler", args.scheduler]
    elif args.jobs_given:
        words += ["--jobs", str(args.jobs)]
    if args.json:
        words.append("--json")
    return shlex.join([*words, "--out", str(out), "--resume"])


def run(args) -> int | None:
    args.jobs_given, args.jobs = args.jobs is not None, 2 if args.jobs is None else args.jobs
    positive(args, "trials", "jobs")
    seed_of(args)
    if args.scheduler is not None and args.jobs_given:
        raise CommandError("give --jobs or --scheduler, not both")
    if args.resume and not args.out:
        raise CommandError("--resume needs --out DIR, the folder of the interrupted sweep")
    if not args.out:
        return _run(args, None)
    out = output_dir(args.out, (*SWEEP_FILES, PARTIAL_NAME))
    with out_lock(out, "sweep"):
        return _run(args, out)


def _run(args, out: Path | None) -> int | None:
    from dexter_drake.app.report import print_sweep
    from dexter_drake.experiments.sweep import REGIONS, run_sweep

    seed = seed_of(args)
    partial = out / PARTIAL_NAME if out is not None else None
    done: dict[int, dict] = {}
    if partial is not None:
        header = partial_header(seed, args.trials, args.region)
        if partial.exists():
            found, rows = read_partial(partial)
            difference = _difference(found, header)
            if not args.resume:
                if difference is None:
                    raise CommandError(f"{partial} holds {len(rows)} finished trials of this sweep, "
                                       f"interrupted: add --resume to continue it, or delete the "
                                       f"file to start again")
                raise CommandError(f"{partial} holds {len(rows)} finished trials of another sweep "
                                   f"({_describe(found)}): resume that one, give another --out, or "
                                   f"delete the file")
            if difference is not None:
                raise CommandError(f"cannot resume from {partial}: {difference}")
            done = resumed_rows(rows, seed, args.trials, partial)
        elif args.resume:
            raise CommandError(f"nothing to resume: no {partial} (a finished sweep leaves sweep.json "
                               f"and no partial file)")
        if done:  # the header and the rows kept, without a line a kill may have cut short
            try:
                write_lines(partial, [header, *done.values()])
            except OSError as e:
                raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    finished = [len(done)]

    def save_row(row: dict) -> None:  # a long sweep keeps what it has measured if it is stopped
        if partial is not None:
            try:
                if not finished[0]:  # the first row: a run that fails before any leaves no file
                    write_lines(partial, [header])
                append_line(partial, row)
            except OSError as e:  # a full disk: the rows kept so far stay resumable
                raise CommandError(f"cannot write to --out {out}: {e.strerror or e}; {finished[0]} "
                                   f"finished trials kept in {partial} (--resume continues)") from None
        finished[0] += 1
    try:
        try:
            data = run_sweep(args.trials, seed, args.jobs, args.scheduler, progress=not args.json,
                             on_row=save_row, region=REGIONS[args.region], done=done)
        except ValueError as e:  # a resumed row that is not its trial's plan
            raise CommandError(f"cannot resume from {partial}: {e}") from None
        written = write_sweep(data, out) if out is not None else []
    except KeyboardInterrupt:
        if partial is not None and partial.exists():
            kept = f"kept in {partial}; continue with: {_resume_command(args, out)}"
        else:
            kept = "nothing kept" + ("" if partial is not None else " (no --out)")
        print(f"dexter-drake sweep: interrupted{interrupted_by()}: {finished[0]} of {args.trials} trials "
              f"finished, {kept}", file=sys.stderr, flush=True)
        return interrupted_exit_code()
    if partial is not None:
        with contextlib.suppress(FileNotFoundError):
            partial.unlink()
    if args.json:
        print(json.dumps({"trials": data["trials"], "summary": data["summary"]}, allow_nan=False))
        return None
    print_sweep(data)
    for path in written:
        print(f"wrote {path}")
    return None


def write_lines(path: Path, items: list) -> None:
    """`items` as JSON lines in `path`, written atomically (a fresh temporary file, then a rename
    that replaces a link at `path`, never writing through it); ValueError, and nothing written,
    for an item JSON cannot hold (NaN)."""
    from dexter_drake.files import write_atomically

    text = "".join(json.dumps(item, allow_nan=False) + "\n" for item in items)
    write_atomically(path, text.encode())


def append_line(path: Path, item) -> None:
    """`item` as one more JSON line at the end of the existing regular file `path`, opened without
    following a link (`files.open_existing`)."""
    from dexter_drake.files import open_existing

    line = (json.dumps(item, allow_nan=False) + "\n").encode()
    fd = open_existing(path, os.O_WRONLY | os.O_APPEND)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)
