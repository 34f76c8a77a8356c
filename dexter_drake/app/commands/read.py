"""`dexter-drake read`: the pixels-only barcode reader on image files. For each image: found or
not, the barcode's corners in pixel coordinates (u right, v down; TL, TR, BR, BL), pixels per
period, the class among --candidates, and the text zxing-cpp decodes.

Exit code 0 if a barcode was found in every image, 1 if in any it was not (the output is printed
all the same), 2 for bad input: a missing or unreadable image file, or empty --candidates, reported
as one line before any image is read.
"""

from __future__ import annotations

import json
from pathlib import Path

from dexter_drake.app.commands.common import EXIT_NOT_FOUND, CommandError


def candidate_patterns(text: str | None):
    """The --candidates option as patterns (None: decode only), or CommandError."""
    from dexter_drake.perception.barcodes import label_pattern

    if text is None:
        return None
    names = [c.strip() for c in text.split(",") if c.strip()]
    if not names:
        raise CommandError("--candidates is empty: give Code 39 texts or paper pattern names, A,B,C")
    try:
        return tuple(label_pattern(name) for name in names)
    except ValueError as e:
        raise CommandError(f"--candidates: {e}") from None


def load_image(path: Path):
    """The image file at `path` as an RGB uint8 array (rows, columns, 3), or CommandError."""
    import cv2
    import numpy as np

    if not path.is_file():
        raise CommandError(f"no such image file: {path}")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None or image.size == 0:
        raise CommandError(f"not an image OpenCV can read: {path}")
    return np.ascontiguousarray(image[..., ::-1])


def run(args) -> int:
    from dexter_drake.app.report import print_reading
    from dexter_drake.perception.reader import read_barcode
    from dexter_drake.plain_data import json_safe

    pool = candidate_patterns(args.candidates)
    paths = [Path(p) for p in args.image]
    images = [load_image(path) for path in paths]  # every file checked before any is read
    readings = [read_barcode(image, pool) for image in images]
    if args.json:
        data = [json_safe(r.to_dict()) for r in readings]
        if len(paths) == 1:
            print(json.dumps(data[0], indent=2))
        else:
            print(json.dumps([{"path": str(p), **d} for p, d in zip(paths, data, strict=True)], indent=2))
    else:
        for path, reading in zip(paths, readings, strict=True):
            print_reading(path, reading)
    return 0 if all(r.found for r in readings) else EXIT_NOT_FOUND
