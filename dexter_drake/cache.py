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
- a fingerprint of every ``.py`` file of the package and every file of ``models/``, and the
  versions of drake, numpy, opencv and zxing-cpp (the renderer, the camera model, the decoders),

so a value computed by other code or other models is never read: any edit makes a new key. A
cache that cannot be read or written is silently bypassed (the value is computed as without it);
``DEXTER_DRAKE_NO_CACHE=1`` turns it off. Values are JSON floats (``inf`` included), written
atomically (a temporary file renamed), so parallel workers never read half a file;
`disk_cached_json` keeps any JSON value the same way (the eyes' detector calibration).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGE_DIR = Path(__file__).resolve().parent
CHECKOUT_MODELS = PACKAGE_DIR.parent / "models"  # a source checkout's models (a wheel ships them inside)
DISTRIBUTIONS = ("drake", "numpy", "opencv-python-headless", "zxing-cpp")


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
    """sha256 of the package's .py files, the models' files (paths and contents) and the
    versions of the distributions that render and read (`DISTRIBUTIONS`)."""
    digest = hashlib.sha256()
    in_wheel = (PACKAGE_DIR / "dexter" / "sdf").is_dir()  # an installed wheel ships the models inside
    roots = [PACKAGE_DIR] + ([CHECKOUT_MODELS] if not in_wheel and CHECKOUT_MODELS.is_dir() else [])
    files = [p for root in roots for p in sorted(root.rglob("*"))
             if p.is_file() and "__pycache__" not in p.parts]
    for path in files:
        digest.update(str(path.relative_to(PACKAGE_DIR.parent)).encode())
        digest.update(path.read_bytes())
    for name in DISTRIBUTIONS:
        try:
            version = metadata.version(name)
        except metadata.PackageNotFoundError:
            version = "absent"
        digest.update(f"{name}=={version}".encode())
    return digest.hexdigest()


def cache_key(func: Callable, args: tuple, kwargs: dict) -> str:
    """The file stem of `func(*args, **kwargs)`'s value: its name and a hash of everything above."""
    text = json.dumps([func.__module__, func.__qualname__, [repr(a) for a in args],
                       sorted((k, repr(v)) for k, v in kwargs.items()), code_fingerprint()])
    return f"{func.__name__}-{hashlib.sha256(text.encode()).hexdigest()[:32]}"


def disk_cached(func: Callable[..., float]) -> Callable[..., float]:
    """`func` (deterministic, float-valued) with its values kept on disk across processes."""
    return disk_cached_json(func, decode=float)


def disk_cached_json(func: Callable[..., Any], decode: Callable[[Any], Any] = lambda value: value
                     ) -> Callable[..., Any]:
    """`func` (deterministic, its value made of JSON types: numbers, strings, lists, dicts) with
    its values kept on disk across processes, as `disk_cached` keeps floats (the detector's
    calibration, estimation.calibration, is a dict of them). `decode` checks and converts a value,
    read or computed (a value it rejects on reading is computed again)."""

    @functools.wraps(func)
    def cached(*args, **kwargs):
        if os.environ.get("DEXTER_DRAKE_NO_CACHE") == "1":
            return func(*args, **kwargs)
        path = cache_dir() / f"{cache_key(func, args, kwargs)}.json"
        try:
            return decode(json.loads(path.read_text())["value"])
        except (OSError, ValueError, KeyError, TypeError):
            pass
        value = decode(func(*args, **kwargs))
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as f:
                json.dump({"value": value, "function": f"{func.__module__}.{func.__qualname__}"}, f)
            os.replace(f.name, path)
        except (OSError, TypeError, ValueError):
            pass
        return value

    return cached
