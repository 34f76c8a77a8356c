"""What the commands share: the exit codes, CommandError, and checks and writers of their arguments
and outputs. Standard library only."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from dexter_drake.errors import DexterDrakeError

EXIT_NOT_FOUND = 1  # `read`: no barcode found in an image
EXIT_BAD_INPUT = 2  # a usage error or bad input, reported as one line on stderr

# The most work one command line may ask for; past these a typo (an extra zero, `inf`), not an
# experiment, is the likely cause, and the run would go on for days or exhaust the machine before
# saying so.
# --duration of hold, fig4, fig5 and reach, simulated s: ten minutes is 100 times the longest phase
# the paper's figures simulate (φ_cg's 6 s) and hours of CPU time at the plant's step.
MAX_DURATION_S = 600.0
# --trials of fig5, fig10, sweep and fusion: 10 000 whole inspections are weeks of CPU time, and
# enough trials to resolve a success rate to ±0.2 %.
MAX_TRIALS = 10_000
# --jobs: 64 worker processes, or four per CPU on a larger machine; each worker builds its own
# stations (hundreds of MB), so more than a few per CPU only adds memory, not speed.
MAX_JOBS = max(64, 4 * (os.cpu_count() or 1))
# The upper limit of each bounded option, by its attribute name in the parsed arguments.
LIMITS = {"duration": MAX_DURATION_S, "trials": MAX_TRIALS, "jobs": MAX_JOBS}


class CommandError(DexterDrakeError):
    """Bad command-line input, reported as one line and exit code 2."""


def output_dir(path: str) -> Path:
    """An existing or creatable, writable directory for --out, or CommandError."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CommandError(f"cannot create --out directory {out}: {e.strerror}") from None
    if not os.access(out, os.W_OK):
        raise CommandError(f"--out directory {out} is not writable")
    return out


def check_output_dir(path: str) -> Path:
    """CommandError unless --out `path` is a writable directory or could be created as one; creates
    nothing. For a command that writes its --out only after a long run, so that a file or a
    read-only folder in its place is refused before the run, not after it."""
    out = Path(path)
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        what = ("is not a directory" if existing == out
                else f"cannot be created: {existing} is not a directory")
        raise CommandError(f"--out {out} {what}")
    if not os.access(existing, os.W_OK | os.X_OK):
        what = "is not writable" if existing == out else f"cannot be created: {existing} is not writable"
        raise CommandError(f"--out {out} {what}")
    return out


def file_stem(text: str, what: str) -> str:
    """`text` if it is a plain file name without a folder (no '/' or '\\', not '.' or '..', no NUL,
    not empty), else CommandError naming the option `what`: a name that carries a folder would
    write outside --out."""
    if not text or text in (".", "..") or "/" in text or "\\" in text or "\0" in text:
        raise CommandError(f"{what} must be a plain file name without a folder, got {text!r}")
    if len(os.fsencode(text)) > 200:  # room for the suffix and a temporary name's within 255 bytes
        raise CommandError(f"{what} is longer than 200 bytes")
    return text


def seed_of(args, default: int = 0) -> int:
    """--seed, a non-negative integer (numpy's generators take no negative seeds)."""
    seed = default if args.seed is None else args.seed
    if seed < 0:
        raise CommandError(f"--seed must be a non-negative integer, got {seed}")
    return seed


def positive(args, *names) -> None:
    """CommandError unless each of the options `names` is positive and, for the options in
    `LIMITS`, finite and at most its limit."""
    for name in names:
        value = getattr(args, name)
        if not value > 0:  # NaN too
            raise CommandError(f"--{name} must be positive, got {value}")
        limit = LIMITS.get(name)
        if limit is not None and not value <= limit:  # inf too
            raise CommandError(f"--{name} must be at most {limit:g}, got {value}")


def floats(text: str, what: str) -> list[float]:
    """Comma-separated finite numbers, or CommandError naming the option `what`."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise CommandError(f"{what} must be comma-separated numbers, got '{text}'") from None
    if not all(math.isfinite(v) for v in values):
        raise CommandError(f"{what} must be finite numbers, got '{text}'")
    return values


def write_json_atomically(data, path: Path) -> Path:
    """Write `data` as JSON (no NaN: `fig5.without_nan`) via a temporary file and a rename."""
    import tempfile

    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as f:
            json.dump(data, f, indent=1, allow_nan=False)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return path


def write_figure(make_figure, data: dict, out: Path, name: str) -> list[Path]:
    """<name>.png and <name>.json in `out`, each written atomically."""
    from dexter_drake.app.plots import save_atomically

    try:
        png = save_atomically(make_figure(data), out / f"{name}.png")
        temporary = out / f".{name}.json.tmp"
        temporary.write_text(json.dumps(data, indent=2))
        os.replace(temporary, out / f"{name}.json")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    return [png, out / f"{name}.json"]


def batch_command(args, experiment):
    """Check --trials/--jobs/--out, run `experiment(trials, seed, jobs, scheduler, progress)`;
    (the output folder or None, its result). An unreachable scheduler raises BatchError."""
    positive(args, "trials", "jobs")
    seed = seed_of(args)
    out = output_dir(args.out) if args.out else None
    return out, experiment(args.trials, seed, args.jobs, args.scheduler, progress=not args.json)
