"""Files read with a bound and written without following a link. Standard library only.

What a user names (a scenario, a law file, an image) or what sits in a folder others may write
(a cache record, a shared --out) is read through `read_bytes`/`read_text`: a regular file only (a
FIFO would block the read for ever, a link to ``/dev/zero`` would fill the memory) of at most a
given size, opened without blocking so that even a FIFO is refused at once. What the package
writes is created new (`create_new`: ``O_CREAT | O_EXCL | O_NOFOLLOW``, so a planted symbolic link
or an existing file is never opened for writing) or written to a fresh temporary file beside its
target and renamed onto it (`write_atomically`), a rename replacing a link, never writing through
it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from pathlib import Path

from dexter_drake.errors import DexterDrakeError

# Bounds of what the package reads (each caller names its own): a scenario or law file is a page
# of YAML, a cache record a few kB; a megabyte is a thousand times either.
MAX_TEXT_BYTES = 1 << 20
# The largest image the package decodes: 8192 x 8192 pixels (200 MB as RGB, seconds to search). A
# larger one (a 30000 x 30000 PNG is 2.7 GB decoded) is refused from its header; OpenCV is given
# the same limit before it is imported (the package's __init__).
MAX_IMAGE_PIXELS = 8192 * 8192
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


class FileRefusedError(DexterDrakeError, OSError):
    """A file that is not read or written as asked: not a regular file, too large, or a link where
    the package writes. An OSError too, so that a caller that treats an unreadable file as absent
    (a cache) does the same with this one; ``strerror`` is the one-line reason."""

    def __str__(self) -> str:
        return self.strerror or super().__str__()


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISDIR, "a directory"), (stat.S_ISLNK, "a symbolic link"),
                       (stat.S_ISREG, "a regular file")):
        if test(mode):
            return name
    return "a special file"


def read_bytes(path: str | os.PathLike, *, limit: int, what: str = "file") -> bytes:
    """The contents of a regular file (a link to one is followed), read with a bound.

    Args:
        path: The file.
        limit: The most bytes it may hold.
        what: What the file is, for the message ("scenario", "image").

    Returns:
        Its bytes.

    Raises:
        FileRefusedError: A FIFO, a device, a directory or a file larger than `limit` (opened
            without blocking, so a FIFO is refused at once), naming `what`.
        OSError: It cannot be opened (FileNotFoundError for no file).
    """
    fd = os.open(path, os.O_RDONLY | _NONBLOCK | _CLOEXEC)  # a FIFO opens at once, to be refused
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise FileRefusedError(errno.EINVAL, f"{what} {path} is {_kind(info.st_mode)}, not a "
                                   f"regular file", str(path))
        if info.st_size > limit:
            raise _too_large(path, what, limit)
        chunks, size = [], 0
        while size <= limit:  # a file that grows while it is read stops at the bound too
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise _too_large(path, what, limit)
        return b"".join(chunks)
    finally:
        os.close(fd)


def _too_large(path, what: str, limit: int) -> FileRefusedError:
    return FileRefusedError(errno.EFBIG, f"{what} {path} is larger than {limit:,} bytes", str(path))


def read_text(path: str | os.PathLike, *, limit: int = MAX_TEXT_BYTES, what: str = "file") -> str:
    """`read_bytes` decoded as UTF-8.

    Args:
        path: The file.
        limit: The most bytes it may hold.
        what: What the file is, for the message.

    Returns:
        Its text.

    Raises:
        FileRefusedError: As `read_bytes`, and for bytes that are not UTF-8 text (a binary file
            given as a YAML one).
        OSError: It cannot be opened.
    """
    data = read_bytes(path, limit=limit, what=what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise FileRefusedError(errno.EILSEQ, f"{what} {path} is not UTF-8 text (byte {e.start})",
                               str(path)) from None


def refuse_link(path: str | os.PathLike, what: str = "file", folder: bool = False) -> None:
    """Refuse to write a file (or a `folder`) where a link or another kind of file stands.

    Args:
        path: The file the package is about to write; absent is fine.
        what: What it is, for the message.
        folder: Whether `path` is a folder (then a directory there is fine, a file is not).

    Raises:
        FileRefusedError: `path` is a symbolic link (dangling or not), or exists and is not a
            regular file (a directory).
    """
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(info.st_mode):
        raise FileRefusedError(errno.ELOOP, f"{what} {path} is a symbolic link; not writing through "
                               f"it (remove it)", str(path))
    if not (stat.S_ISDIR if folder else stat.S_ISREG)(info.st_mode):
        wanted = "a directory" if folder else "a regular file"
        raise FileRefusedError(errno.EEXIST, f"{what} {path} is {_kind(info.st_mode)}, not {wanted}; "
                               f"not writing over it", str(path))


def create_new(path: str | os.PathLike, mode: int = 0o644) -> int:
    """Create a file that nothing stood at (``O_CREAT | O_EXCL | O_NOFOLLOW``).

    Args:
        path: The file to create.
        mode: Its permissions.

    Returns:
        A file descriptor open for writing.

    Raises:
        FileExistsError: Anything is at `path` already, a symbolic link included.
        OSError: It cannot be created.
    """
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC, mode)


def open_existing(path: str | os.PathLike, flags: int) -> int:
    """Open an existing regular file, never through a link (``O_NOFOLLOW``, without blocking).

    Args:
        path: The file.
        flags: `os.open`'s flags (``os.O_RDONLY``, ``os.O_WRONLY | os.O_APPEND``).

    Returns:
        A file descriptor.

    Raises:
        FileRefusedError: `path` is a symbolic link or not a regular file.
        OSError: It cannot be opened (FileNotFoundError for no file).
    """
    try:
        fd = os.open(path, flags | _NOFOLLOW | _NONBLOCK | _CLOEXEC)
    except OSError as e:
        if e.errno == errno.ELOOP:
            refuse_link(path)
        raise
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise FileRefusedError(errno.EINVAL, f"{path} is {_kind(info.st_mode)}, not a regular file",
                               str(path))
    return fd


def write_atomically(path: str | os.PathLike, data: bytes, mode: int = 0o644) -> Path:
    """Write `data` to a new temporary file beside `path` and rename it onto `path`.

    Readers see the old file or the whole new one; a link at `path` is replaced, never written
    through; nothing is left where it fails.

    Args:
        path: The file to write.
        data: Its contents.
        mode: Its permissions.

    Returns:
        `path`.

    Raises:
        OSError: The folder cannot be written (a full disk, a read-only folder).
    """
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as f:
            f.write(data)
        os.chmod(temporary, mode)
        os.replace(temporary, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
    return path
