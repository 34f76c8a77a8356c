"""The per-user cache folder, and a disk cache in it for deterministic measurements (ρ*).

Everything dexter_drake caches lives under `cache_dir()`: the measurements below (``*.json``),
numba's compiled kernels (``numba/``, control/_numba.py) and the OBJ copies of STL meshes
(``meshes/``, robots/loading.py). Each cache is optional: where the folder cannot be created or
written (a read-only home, no home), the code computes without it.

ρ*, the pixels per period a class needs (Sec. VI-C; `experiments.read_reliability`,
`perception.decision`), is measured by rendering and reading the class's patterns at many depths:
seconds of CPU in every process that builds an inspection (the `inspect` command, each batch
worker, each test worker). The measurement is seeded and deterministic, so its value is a
function of its arguments and of the code and models that compute it. `disk_cached` stores it
under the user's cache folder (``$DEXTER_DRAKE_CACHE_DIR``, else ``$XDG_CACHE_HOME/dexter_drake``,
else ``~/.cache/dexter_drake``), keyed by

- the function's module and name and its arguments (their ``repr``),
- a fingerprint of every ``.py`` file of the package and every file of ``models/``, the Python
  implementation and version, and the versions of drake, numpy, opencv, zxing-cpp and
  python-barcode (the renderer, the camera model, the decoders, the patterns' encoder),

so a value computed by other code or other models is never read: any edit makes a new key. A
record is trusted only as far as it can be checked: it holds its own key (the function, the
arguments' ``repr`` and the fingerprint), which must equal the reader's, and its value must pass
the function's `check` (ρ* within the range its sweep can give, a calibration with every field and
each in range); a record that fails either (a file copied or planted under another name, another
version's format, a truncated file, one larger than `MAX_RECORD_BYTES` or not a regular file) is
measured afresh and replaced. Only values are kept: a
measurement that fails raises, and nothing is written. A cache that cannot be read or written is
silently bypassed (the value is computed as without it); ``DEXTER_DRAKE_NO_CACHE=1`` turns it
off. Values are JSON floats (``inf`` included), written atomically (a temporary file renamed), so
parallel workers never read half a file; `disk_cached_json` keeps any JSON value the same way (the
eyes' detector calibration).

**Shipped measurements.** The package also carries measured values as data (``measured/``,
`SHIPPED_DIR`), written when it is built by `ship_measurement` (scripts/ship_measurements.py), so
that the first run after an install reads them instead of measuring. A shipped record is keyed
more narrowly than the user cache's: by the function and its arguments and a fingerprint
(`files_fingerprint`) of exactly the package's modules that the process which measured it had
loaded (a fresh process that did nothing else: every line of code the value depends on), every
model file and the same distributions' and Python's versions. It is read when the user cache has
no record and only if that fingerprint, computed afresh from the files installed, equals the
record's and its value passes the function's check; otherwise the value is measured as before.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import hashlib
import inspect
import json
import math
import os
import platform
import tempfile
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

from dexter_drake.files import read_text

PACKAGE_DIR = Path(__file__).resolve().parent
SHIPPED_DIR = PACKAGE_DIR / "measured"  # measured values shipped as data (module doc)
CHECKOUT_MODELS = PACKAGE_DIR.parent / "models"  # a source checkout's models (a wheel ships them inside)
DISTRIBUTIONS = ("drake", "numpy", "opencv-python-headless", "zxing-cpp", "python-barcode")
# The largest record read back: a value (a float, a calibration of a few dozen numbers) and its key
# are a few kB; anything larger, or not a regular file (a FIFO, a link to /dev/zero), is measured
# afresh and replaced.
MAX_RECORD_BYTES = 1 << 20


def cache_dir() -> Path:
    """The per-user cache folder (see the module docstring); it may not exist or be writable.

    Without ``$HOME`` and a home directory in the password database, a path that cannot be
    created (so every cache is bypassed)."""
    explicit = os.environ.get("DEXTER_DRAKE_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            base = Path.home() / ".cache"
        except (RuntimeError, KeyError):  # no home directory to be found
            return Path(os.devnull) / "dexter_drake"
    return Path(base) / "dexter_drake"


def writable_cache_dir(name: str) -> Path | None:
    """``cache_dir() / name``, created if need be, or None when it cannot be created or written
    (a read-only or missing home): the caller then works without that cache."""
    folder = cache_dir() / name
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
            pass
    except OSError:
        return None
    return folder


@functools.cache
def code_fingerprint() -> str:
    """sha256 of the package's .py files, the models' files (paths and contents), the Python
    implementation and version and the versions of the distributions that render, encode and read
    (`DISTRIBUTIONS`)."""
    digest = hashlib.sha256()
    in_wheel = (PACKAGE_DIR / "dexter" / "sdf").is_dir()  # an installed wheel ships the models inside
    roots = [PACKAGE_DIR] + ([CHECKOUT_MODELS] if not in_wheel and CHECKOUT_MODELS.is_dir() else [])
    files = [p for root in roots for p in sorted(root.rglob("*"))
             if p.is_file() and "__pycache__" not in p.parts and SHIPPED_DIR not in p.parents]
    for path in files:
        digest.update(str(path.relative_to(PACKAGE_DIR.parent)).encode())
        digest.update(path.read_bytes())
    _add_versions(digest)
    return digest.hexdigest()


def _add_versions(digest) -> None:
    """The versions of `DISTRIBUTIONS` and Python's, into `digest`."""
    for name in DISTRIBUTIONS:
        try:
            version = metadata.version(name)
        except metadata.PackageNotFoundError:
            version = "absent"
        digest.update(f"{name}=={version}".encode())
    digest.update(f"{platform.python_implementation()}=={platform.python_version()}".encode())


def _models_root() -> Path:
    """models/sdf of a checkout, or its copy dexter/sdf inside an installed wheel."""
    installed = PACKAGE_DIR / "dexter" / "sdf"
    return installed if (installed / "package.xml").is_file() else CHECKOUT_MODELS / "sdf"


def files_fingerprint(modules: list[str]) -> str:
    """sha256 of the package files `modules` (paths relative to the package folder; a missing one
    hashes as absent), every model file (relative to the models' folder, the same in a checkout
    and a wheel), the versions of `DISTRIBUTIONS` and Python's."""
    digest = hashlib.sha256()
    for name in sorted(modules):
        path = PACKAGE_DIR / name
        digest.update(name.encode())
        digest.update(path.read_bytes() if path.is_file() else b"absent")
    root = _models_root()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    _add_versions(digest)
    return digest.hexdigest()


def loaded_modules() -> list[str]:
    """The package's modules this process has loaded, as paths relative to the package folder."""
    import sys

    files = []
    for module in list(sys.modules.values()):
        path = getattr(module, "__file__", None)
        if path and Path(path).resolve().is_relative_to(PACKAGE_DIR):
            files.append(str(Path(path).resolve().relative_to(PACKAGE_DIR)))
    return sorted(set(files))


def _call_record(func: Callable, arguments: dict) -> list:
    return [func.__module__, func.__qualname__, sorted([k, repr(v)] for k, v in arguments.items())]


def shipped_path(func: Callable, arguments: dict) -> Path:
    """Where the shipped record of `func` called with `arguments` (by name, defaults included) is."""
    text = json.dumps(_call_record(func, arguments))
    return SHIPPED_DIR / f"{func.__name__}-{hashlib.sha256(text.encode()).hexdigest()[:32]}.json"


def _shipped_value(func: Callable, arguments: dict) -> tuple[bool, Any]:
    """(True, value) of a current shipped record of the call, else (False, None)."""
    try:
        record = json.loads(shipped_path(func, arguments).read_text())
        if record["call"] == _call_record(func, arguments) and \
                record["fingerprint"] == files_fingerprint(record["modules"]):
            return True, record["value"]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    return False, None


def ship_measurement(cached: Callable, *args, **kwargs) -> Path:
    """Measure `cached(*args, **kwargs)` (a `disk_cached_json` function) afresh and write its
    shipped record (module doc), keyed by the modules loaded in this process once it has measured.

    Returns:
        The record's path under `SHIPPED_DIR`.
    """
    func = cached._measures
    bound = inspect.signature(func).bind(*args, **kwargs)
    bound.apply_defaults()
    arguments = dict(bound.arguments)
    raw = func(*args, **kwargs)
    cached._decode(raw, arguments)  # a value out of its range is not shipped
    modules = loaded_modules()
    path = shipped_path(func, arguments)
    _write_record(path, {"call": _call_record(func, arguments), "value": raw,
                         "modules": modules, "fingerprint": files_fingerprint(modules)})
    return path


def key_record(func: Callable, args: tuple, kwargs: dict) -> list:
    """What identifies `func(*args, **kwargs)`'s value (module doc): its module and name, its
    arguments' ``repr`` and the code's fingerprint. A record on disk holds it, to be compared."""
    return [func.__module__, func.__qualname__, [repr(a) for a in args],
            sorted([k, repr(v)] for k, v in kwargs.items()), code_fingerprint()]


def cache_key(func: Callable, args: tuple, kwargs: dict) -> str:
    """The file stem of `func(*args, **kwargs)`'s value: its name and a hash of `key_record`."""
    text = json.dumps(key_record(func, args, kwargs))
    return f"{func.__name__}-{hashlib.sha256(text.encode()).hexdigest()[:32]}"


def finite_or_inf(value: Any) -> float:
    """A measured float: a number, finite or +inf (never NaN, −inf or a bool), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"not a number: {value!r}")
    value = float(value)
    if math.isnan(value) or value == -math.inf:
        raise ValueError(f"not a measured value: {value}")
    return value


def disk_cached(func: Callable[..., float] | None = None, *,
                check: Callable[..., None] | None = None) -> Callable:
    """`func` (deterministic, float-valued) with its values kept on disk across processes.
    `check(value, **arguments)` (the call's arguments by name, defaults included) raises
    ValueError for a value outside the range `func` can give: such a record is measured again,
    and such a computed value is not kept. Use as ``@disk_cached`` or ``@disk_cached(check=...)``."""
    if func is None:
        return functools.partial(disk_cached, check=check)

    def decode(value, arguments):
        value = finite_or_inf(value)
        if check is not None:
            check(value, **arguments)
        return value

    return disk_cached_json(func, decode=decode)


def _write_record(path: Path, record: dict) -> None:
    """`record` as JSON at `path`, atomically (a temporary file renamed); nothing where it fails."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    except OSError:
        return
    try:
        with os.fdopen(handle, "w") as f:
            json.dump(record, f)
        os.replace(temporary, path)
    except (OSError, TypeError, ValueError):
        with contextlib.suppress(OSError):
            os.unlink(temporary)


def _as_is(value: Any, arguments: dict) -> Any:
    return value


_ON_MEASURE: contextvars.ContextVar[Callable[[Callable, dict], None] | None] = contextvars.ContextVar(
    "dexter_drake_on_measure", default=None)


@contextlib.contextmanager
def announcing_measurements(callback: Callable[[Callable, dict], None]):
    """Within this block, `callback(func, arguments)` is called before a cached function measures
    a value it found no record of (so a command can say it is doing work it does once)."""
    token = _ON_MEASURE.set(callback)
    try:
        yield
    finally:
        _ON_MEASURE.reset(token)


def disk_cached_json(func: Callable[..., Any], decode: Callable[[Any, dict], Any] = _as_is
                     ) -> Callable[..., Any]:
    """`func` (deterministic, its value made of JSON types: numbers, strings, lists, dicts) with
    its values kept on disk across processes, as `disk_cached` keeps floats (the detector's
    calibration, dexter.calibration, is a dict of them). `decode(value, arguments)` (the call's
    arguments by name, defaults included) checks and converts a value, read or computed, raising
    ValueError, KeyError or TypeError for one it rejects: a record it rejects is computed again,
    a computed value it rejects is raised as ValueError and not kept."""
    signature = inspect.signature(func)

    @functools.wraps(func)
    def cached(*args, **kwargs):
        bound = signature.bind(*args, **kwargs)
        bound.apply_defaults()
        arguments = dict(bound.arguments)
        if os.environ.get("DEXTER_DRAKE_NO_CACHE") == "1":
            return decode(func(*args, **kwargs), arguments)
        key = key_record(func, args, kwargs)
        path = cache_dir() / f"{cache_key(func, args, kwargs)}.json"
        try:
            record = json.loads(read_text(path, limit=MAX_RECORD_BYTES, what="cache record"))
            if record["key"] == key:
                return decode(record["value"], arguments)
        except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError):
            pass
        shipped, value = _shipped_value(func, arguments)
        if shipped:
            try:
                return decode(value, arguments)
            except (ValueError, KeyError, TypeError):
                pass
        announce = _ON_MEASURE.get()
        if announce is not None:
            announce(func, arguments)
        raw = func(*args, **kwargs)
        try:
            value = decode(raw, arguments)
        except (ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{func.__qualname__} measured a value out of its range: {e}") from None
        _write_record(path, {"value": raw, "key": key,
                             "function": f"{func.__module__}.{func.__qualname__}"})
        return value

    cached._measures, cached._decode = func, decode  # for `ship_measurement`
    return cached
