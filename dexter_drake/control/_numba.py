"""numba, set up to cache compiled functions in the per-user cache folder, or not at all.

Every module that compiles with numba imports `njit` from here, never numba's own: importing this
module first points numba's cache at ``<cache_dir()>/numba`` (`dexter_drake.cache.cache_dir`)
when that folder can be written and the user has not chosen a ``NUMBA_CACHE_DIR`` of their own.
`njit(..., cache=True)` then caches where numba finds a writable place (that folder, or the
user's) and, where it finds none (the package installed read-only, no writable home), compiles in
each process instead of failing at import with numba's "no locator available".
"""

from __future__ import annotations

import os
from pathlib import Path

from dexter_drake.cache import writable_cache_dir


def _configure() -> Path | None:
    """Set NUMBA_CACHE_DIR (before numba is imported) unless the user set it; the folder or None."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    folder = writable_cache_dir("numba")
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = str(folder)
    return folder


NUMBA_CACHE_DIR: Path | None = _configure()
"""Where numba caches this package's kernels (None: nowhere of ours; numba's own places or none)."""

import numba  # noqa: E402  (after NUMBA_CACHE_DIR is set)

if NUMBA_CACHE_DIR is not None and not numba.config.CACHE_DIR:
    numba.config.CACHE_DIR = str(NUMBA_CACHE_DIR)  # numba was imported before this module


def njit(*args, cache: bool = False, **kwargs):
    """`numba.njit` (with or without a signature); with `cache`, cached on disk where numba can
    write (module docstring), else compiled without a disk cache."""

    def decorate(func):
        if cache:
            try:
                return numba.njit(*args, cache=True, **kwargs)(func)
            except RuntimeError as e:  # "cannot cache function ...: no locator available for file"
                if "no locator available" not in str(e):
                    raise
        return numba.njit(*args, **kwargs)(func)

    return decorate
