"""What the commands share: the exit codes, CommandError, and checks and writers of their arguments
and outputs. Standard library only."""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import signal
from collections.abc import Iterator
from pathlib import Path

from dexter_drake.errors import DexterDrakeError

EXIT_NOT_FOUND = 1  # `read`: no barcode found in an image
EXIT_BAD_INPUT = 2  # a usage error or bad input, reported as one line on stderr
EXIT_INTERRUPTED = 130  # the shell's code for a command stopped by SIGINT (128 + the signal)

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


# Signals that stop a run as Ctrl-C does (`stop_signals_interrupt`), and the last one received.
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))
_received: list[int] = []
_handling_pid: list[int] = []  # the process that installed the handlers (not a forked worker)


def _interrupt(signum, frame):
    if os.getpid() not in _handling_pid:  # a process forked with the handler: die as by default
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
        return
    _received.append(signum)
    raise KeyboardInterrupt


def _default_in_child() -> None:
    """After a fork: a pool worker dies of SIGTERM at once, as by default, even inside a long call
    into C++ (where a Python handler would wait for it to return)."""
    for s in STOP_SIGNALS:
        if signal.getsignal(s) is _interrupt:
            signal.signal(s, signal.SIG_DFL)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_default_in_child)


@contextlib.contextmanager
def stop_signals_interrupt() -> Iterator[None]:
    """While the block runs, SIGTERM (and SIGHUP, the terminal closing) raise KeyboardInterrupt in
    the main thread, as Ctrl-C's SIGINT does: a run that is told to stop cancels its pending
    trials, terminates its workers, keeps what finished and removes its staging folders instead
    of dying where it stands. The handlers before it are restored after it."""
    _received.clear()
    _handling_pid[:] = [os.getpid()]
    try:
        previous = {s: signal.signal(s, _interrupt) for s in STOP_SIGNALS}
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def interrupted_by() -> str:
    """" by SIGTERM" (or SIGHUP) where that signal stopped this run; "" for Ctrl-C."""
    return f" by {signal.Signals(_received[-1]).name}" if _received else ""


def interrupted_exit_code() -> int:
    """128 + the signal that stopped this run: 130 for Ctrl-C, 143 for SIGTERM."""
    return 128 + (_received[-1] if _received else signal.SIGINT)


def was_stopped() -> bool:
    """Whether a stop signal other than SIGINT has arrived during this run (`stop_signals_interrupt`):
    an error raised then (a worker killed by the same signal) is a consequence of the stop."""
    return bool(_received)


class CommandError(DexterDrakeError):
    """Bad command-line input, reported as one line and exit code 2."""


def output_dir(path: str, names=()) -> Path:
    """An existing or creatable, writable directory for --out, or CommandError; also where one
    of the files `names` the command will write into it is a symbolic link (`no_links`)."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CommandError(f"cannot create --out directory {out}: {e.strerror}") from None
    if not os.access(out, os.W_OK):
        raise CommandError(f"--out directory {out} is not writable")
    no_links(out, names)
    return out


def no_links(out: Path, names) -> None:
    """CommandError where one of the files `names` in --out `out` (a name ending in "/" a folder)
    is a symbolic link or not a regular file (a directory): nothing is written through a link
    planted in a shared folder. Checked before a run (for its one-line refusal) and again by
    `write_all`, which only ever renames onto them."""
    from dexter_drake.files import FileRefusedError, refuse_link

    for name in names:
        try:
            refuse_link(out / name.rstrip("/"), "--out file", folder=name.endswith("/"))
        except FileRefusedError as e:
            raise CommandError(str(e)) from None


LOCK_NAME = ".dexter-drake.lock"


@contextlib.contextmanager
def out_lock(out: Path, command: str) -> Iterator[Path]:
    """Hold --out `out` for this run: CommandError if another live run holds it.

    The lock is `LOCK_NAME` in `out`, holding the writer's pid and command ("PID COMMAND"), locked
    with flock while the run lasts, and removed when it ends. It is created by this run
    (``O_EXCL | O_NOFOLLOW``: a file or link planted there is never opened for writing, so never
    truncated). A lock file left by a run that was killed is removed and created afresh: the
    kernel released its flock with the process. Where flock is not available (some network file
    systems), a lock file whose pid is running is taken as held. A symbolic link or a special file
    in its place is refused."""
    from dexter_drake.files import create_new

    path = out / LOCK_NAME
    while True:
        try:
            fd = create_new(path)
        except FileExistsError:
            _remove_stale_lock(out, path)
            continue
        except OSError as e:
            raise CommandError(f"cannot create the lock file {path}: {e.strerror}") from None
        try:
            held = not _flock(fd, path)
            try:  # a newcomer may have taken our fresh file for a stale one and removed it
                same = not held and os.path.samestat(os.fstat(fd), os.lstat(path))
            except FileNotFoundError:
                same = False
        except BaseException:
            os.close(fd)
            raise
        if same:
            break
        os.close(fd)
    try:
        os.write(fd, f"{os.getpid()} {command}\n".encode())
        yield path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)


def _remove_stale_lock(out: Path, path: Path) -> None:
    """Remove the lock file at `path` if no live run holds it (its flock is free), else
    CommandError naming the holder; CommandError for a link or a special file there."""
    from dexter_drake.files import FileRefusedError, open_existing

    try:
        fd = open_existing(path, os.O_RDONLY)
    except FileNotFoundError:  # removed meanwhile: try to create it again
        return
    except FileRefusedError as e:
        raise CommandError(f"{e}; it is where --out's lock file goes") from None
    except OSError as e:
        raise CommandError(f"cannot open the lock file {path}: {e.strerror}") from None
    try:
        if not _flock(fd, path):
            raise CommandError(f"--out {out} is being written by another run ({_holder(path)}); "
                               f"wait for it to finish or give another --out")
        with contextlib.suppress(FileNotFoundError):
            if os.path.samestat(os.fstat(fd), os.lstat(path)):
                os.unlink(path)
    finally:
        os.close(fd)


def _flock(fd: int, path: Path) -> bool:
    """Take an exclusive flock on `fd` without waiting: False if another open file holds it."""
    try:
        import fcntl
    except ImportError:  # not POSIX
        return not _pid_running(path)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        return not _pid_running(path)  # flock unsupported here: the pid in the file decides
    return True


def _lock_words(path: Path) -> list[str]:
    from dexter_drake.files import read_text

    try:
        return read_text(path, limit=4096, what="lock file").split()
    except OSError:
        return []


def _lock_pid(path: Path) -> int | None:
    try:
        return int(_lock_words(path)[0])
    except (OSError, ValueError, IndexError):
        return None


def _pid_running(path: Path) -> bool:
    pid = _lock_pid(path)
    if pid is None or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def _holder(path: Path) -> str:
    words = _lock_words(path)
    if len(words) >= 2 and words[0].isdigit():
        return f"dexter-drake {words[1]}, pid {words[0]}"
    return f"lock file {path}"


def check_output_dir(path: str, names=()) -> Path:
    """CommandError unless --out `path` is a writable directory or could be created as one, with
    no link at one of the files `names` (`no_links`); creates nothing. For a command that writes
    its --out only after a long run, so that a file or a read-only folder in its place is refused
    before the run, not after it."""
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
    no_links(out, names)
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
        raise CommandError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise CommandError(f"{what} must be finite numbers, got {text!r}")
    return values


def write_json_atomically(data, path: Path) -> Path:
    """Write `data` as JSON (no NaN: `fig5.without_nan`) via a temporary file and a rename
    (`files.write_atomically`)."""
    from dexter_drake.files import write_atomically

    return write_atomically(path, json.dumps(data, indent=1, allow_nan=False).encode())


def write_all(out: Path, writers: dict, created: bool = False) -> list[Path]:
    """Write each file of `writers` (file name → a function writing that file at the path it is
    given) into `out`, all or none: each is written into a fresh private staging folder in `out`
    (``.write-*``, mode 0700: nobody else can put a link where a writer opens its file by name)
    and renamed into place only once every one is written (a rename replaces a file, never writes
    through it; a link at a target is refused first, `no_links`). On an OSError (a full disk, a
    folder made read-only meanwhile) nothing is left, `out` is removed too if this run `created`
    it and it is empty, and CommandError names the cause."""
    import shutil
    import tempfile

    no_links(out, writers)
    staging = None
    try:
        staging = Path(tempfile.mkdtemp(dir=out, prefix=".write-"))
        staged = {out / name: staging / name for name in writers}
        for name, write in writers.items():
            write(staging / name)
        for target, temporary in staged.items():
            os.chmod(temporary, 0o644)
            os.replace(temporary, target)
    except BaseException as e:  # an OSError, or Ctrl-C while writing: none is left half-written
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()  # only if empty
        if isinstance(e, OSError):
            raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
        raise
    shutil.rmtree(staging, ignore_errors=True)
    return list(staged)


def write_figure(make_figure, data: dict, out: Path, name: str) -> list[Path]:
    """<name>.png and <name>.json in `out`, both or neither (`write_all`)."""
    from dexter_drake.app.plots import save_atomically

    figure = make_figure(data)
    png, data_file = figure_files(name)
    return write_all(out, {png: lambda path: save_atomically(figure, path),
                           data_file: lambda path: path.write_text(json.dumps(data, indent=2))})


def figure_files(name: str) -> tuple[str, str]:
    """The files `write_figure` writes: <name>.png and <name>.json."""
    return f"{name}.png", f"{name}.json"


def batch_command(args, experiment, names=()):
    """Check --trials/--jobs/--out (and no link at the files `names` it will hold), run
    `experiment(trials, seed, jobs, scheduler, progress)`; (the output folder or None, its result).
    An unreachable scheduler raises BatchError."""
    positive(args, "trials", "jobs")
    seed = seed_of(args)
    out = output_dir(args.out, names) if args.out else None
    return out, experiment(args.trials, seed, args.jobs, args.scheduler, progress=not args.json)
