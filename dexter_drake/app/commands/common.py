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


def seed_of(args, default: int = 0) -> int:
    """--seed, a non-negative integer (numpy's generators take no negative seeds)."""
    seed = default if args.seed is None else args.seed
    if seed < 0:
        raise CommandError(f"--seed must be a non-negative integer, got {seed}")
    return seed


def positive(args, *names) -> None:
    """CommandError unless each of the options `names` is positive."""
    for name in names:
        value = getattr(args, name)
        if not value > 0:
            raise CommandError(f"--{name} must be positive, got {value}")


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
    if args.trials < 1:
        raise CommandError(f"--trials must be at least 1, got {args.trials}")
    if args.jobs < 1:
        raise CommandError(f"--jobs must be at least 1, got {args.jobs}")
    seed = seed_of(args)
    out = output_dir(args.out) if args.out else None
    return out, experiment(args.trials, seed, args.jobs, args.scheduler, progress=not args.json)
