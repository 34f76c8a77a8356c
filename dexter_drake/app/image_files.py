"""Image files as `read` takes them: checked before any pixel is decoded, decoded one at a time.

An image is refused, in one line, where it is not a regular file, is larger than
`MAX_IMAGE_BYTES`, has a header that gives no size (whatever a decoder would make of it later),
says more than `MAX_IMAGE_PIXELS` pixels, or is cut short (a PNG without its IEND chunk, a JPEG
without its end-of-image marker after its first scan: the codecs would fill the rest with grey
and say so only on stderr). The size is read by this module from a PNG's IHDR chunk or a JPEG's
start-of-frame marker (no decoder involved, so a damaged chunk elsewhere cannot hide it), and by
Pillow's header parser for the other formats. The codecs' own messages (libpng's, libjpeg's) are
kept off stderr while OpenCV decodes: a failed decode is one line quoting the first of them.
OpenCV applies `MAX_IMAGE_PIXELS` too (``OPENCV_IO_MAX_IMAGE_PIXELS``, set by the package's
``__init__`` before anything imports cv2).
"""

from __future__ import annotations

import contextlib
import os
import struct
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from dexter_drake.app.commands.common import CommandError
from dexter_drake.files import MAX_IMAGE_PIXELS

# The largest image file read: a 8192 x 8192 RGB PNG stored without compression is 200 MB.
MAX_IMAGE_BYTES = 256 << 20
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# JPEG start-of-frame markers (baseline, progressive, lossless, ...), each followed by the height
# and width: every SOFn but DHT (C4), JPG (C8) and DAC (CC).
_JPEG_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}


def png_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a PNG's IHDR chunk, which must come first; None if it does not."""
    if len(data) < 24 or data[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", data[16:24])


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a JPEG's first start-of-frame marker, walking the marker segments
    before it; None where they end or are malformed first."""
    k = 2
    while k + 4 <= len(data):
        if data[k] != 0xFF:
            return None
        marker = data[k + 1]
        if marker == 0xFF:  # fill bytes
            k += 1
            continue
        if marker in (0x01, *range(0xD0, 0xD8)):  # markers without a length
            k += 2
            continue
        (length,) = struct.unpack(">H", data[k + 2:k + 4])
        if marker in _JPEG_SOF:
            if length < 7 or k + 9 > len(data):
                return None
            height, width = struct.unpack(">HH", data[k + 5:k + 9])
            return width, height
        if marker == 0xDA or length < 2:  # a scan before any frame header
            return None
        k += 2 + length
    return None


def _pillow_size(path: Path) -> tuple[int, int] | None:
    import warnings

    from PIL import Image, UnidentifiedImageError

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", Image.DecompressionBombWarning)
        saved, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # we apply our own limit
        try:
            with Image.open(path) as image:
                return image.size
        except (UnidentifiedImageError, OSError, ValueError, SyntaxError, struct.error):
            return None
        finally:
            Image.MAX_IMAGE_PIXELS = saved


def image_size(path: Path, data: bytes | None = None) -> tuple[int, int] | None:
    """(width, height) of the image file at `path` (its contents `data`, if read already) from its
    header, without decoding its pixels; None where the header gives none."""
    if data is None:
        with open(path, "rb") as f:
            data = f.read(1 << 16)
    if data.startswith(PNG_SIGNATURE):
        return png_size(data)
    if data.startswith(b"\xff\xd8"):
        return jpeg_size(data)
    return _pillow_size(path)


def cut_short(data: bytes) -> bool:
    """Whether a PNG or JPEG file's contents `data` end before the image does: a PNG without its
    IEND chunk, a JPEG without an end-of-image marker after its first scan (entropy-coded data
    never holds FF D9, so a thumbnail's marker, before the scan, does not count)."""
    if data.startswith(PNG_SIGNATURE):
        return data.rfind(b"IEND") < 0
    if data.startswith(b"\xff\xd8"):
        scan = data.find(b"\xff\xda")
        return scan < 0 or data.find(b"\xff\xd9", scan) < 0
    return False


def check_image_file(path: Path) -> bytes:
    """Read an image file and check it as the module docstring says, without decoding it.

    Args:
        path: The image file.

    Returns:
        Its bytes.

    Raises:
        CommandError: One line: no file, not a regular file, too large, a header that gives no
            size or more than `MAX_IMAGE_PIXELS` pixels, or a PNG or JPEG cut short.
    """
    from dexter_drake.files import read_bytes

    try:
        data = read_bytes(path, limit=MAX_IMAGE_BYTES, what="image")
    except FileNotFoundError:
        raise CommandError(f"no such image file: {path}") from None
    except OSError as e:
        raise CommandError(f"cannot read image {path}: {e.strerror or e}") from None
    size = image_size(path, data)
    if size is None:
        raise CommandError(f"not an image whose size its header gives: {path}")
    if size[0] * size[1] > MAX_IMAGE_PIXELS:
        raise CommandError(f"{path} is {size[0]} x {size[1]} pixels, more than the {MAX_IMAGE_PIXELS:,} "
                           f"(8192 x 8192) an image may have; crop or scale it down")
    if size[0] * size[1] == 0:
        raise CommandError(f"{path} is {size[0]} x {size[1]} pixels: an empty image")
    if cut_short(data):
        raise CommandError(f"{path} is cut short: the file ends before the image does")
    return data


@contextlib.contextmanager
def _stderr_kept(messages: list[str]) -> Iterator[None]:
    """While the block runs, what C code writes to file descriptor 2 goes to `messages` (its
    lines) instead of the terminal."""
    try:
        saved = os.dup(2)
    except OSError:  # no stderr to redirect
        yield
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            messages.extend(sink.read(1 << 16).decode(errors="replace").splitlines())


def load_image(path: Path):
    """Decode an image file once it passes `check_image_file`, the codecs' messages kept off stderr.

    Args:
        path: The image file.

    Returns:
        Its pixels as an RGB uint8 array (rows, columns, 3), as OpenCV decodes them (EXIF
        orientation applied, 16 bits reduced to 8).

    Raises:
        CommandError: One line: a check failed, or OpenCV cannot decode it (quoting the codec's
            first message).
    """
    import cv2
    import numpy as np

    data = check_image_file(path)
    messages: list[str] = []
    with _stderr_kept(messages):
        try:
            image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        except cv2.error as e:  # OpenCV's own checks (its pixel limit)
            image = None
            messages.append(str(e).strip().splitlines()[-1])
    if image is None or image.size == 0:
        said = next((m.strip() for m in messages if m.strip()), "")
        raise CommandError(f"not an image OpenCV can read: {path}" + (f" ({said})" if said else ""))
    return np.ascontiguousarray(image[..., ::-1])


def checked_images(paths: Iterable[Path]) -> Iterator:
    """The images of `paths`, decoded one at a time, once every file has passed its checks.

    Args:
        paths: The image files.

    Returns:
        An iterator of `load_image`'s arrays, each decoded when it is reached (only one is held
        in memory).

    Raises:
        CommandError: A file fails `check_image_file` (before any image is decoded).
    """
    paths = list(paths)
    for path in paths:
        check_image_file(path)
    return (load_image(path) for path in paths)
