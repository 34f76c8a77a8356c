"""The pixels-only reader, zxing-cpp and OpenCV's barcode detector on real Code 39 images.

    PYTHONPATH=. python scripts/benchmarks/reader.py [--data tests/data/real_code39] [--frames 20]

Each image of the real set (`tests/data/real_code39/expected.json`: photographs, scans and
screenshots from public barcode-reader test suites) is read as given, turned 90°, 180° and 270°,
tilted 30° in the image plane (about its centre, on a canvas grown to hold it all, the border
replicated) and keystoned (a perspective warp that narrows the top edge to 75 % of the bottom one,
as a camera pitched towards the label's lower edge sees it); the canvas beyond the picture is its
edge replicated, and in two more variants the picture's white (its 95th percentile) — replication
smears a bar that runs into the picture's edge into a long streak. Printed per reader and variant:

- found: the share of images where the reader reports a symbol (ours: `Reading.found`; zxing-cpp:
  any Code 39 result; OpenCV: any detected barcode);
- correct: the share whose decoded text is the expected one (full-ASCII Code 39 as ASCII or as
  its plain symbol characters; for zxing-cpp and OpenCV any one of the texts they return);
- wrong: the number of images with a decoded text that is neither the expected one nor another
  symbol known to be in the same picture.

Then the median time of our `read_barcode` (no candidates) per 640 × 480 image of the set as given,
in ms, in this process (imports excluded).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import cv2
import numpy as np
import zxingcpp

from dexter_drake.perception.camera_model import luma
from dexter_drake.perception.decoder import symbol_characters
from dexter_drake.perception.reader import read_barcode

DATA = Path(__file__).resolve().parents[2] / "tests" / "data" / "real_code39"
TILT_DEG = 30.0
KEYSTONE_TOP = 0.75  # the keystoned top edge's length over the bottom edge's


def load(data: Path) -> list[tuple[str, np.ndarray, set[str], set[str]]]:
    """(file, gray uint8 image, accepted texts, other symbols' texts) for each image of the set."""
    items = []
    for entry in json.loads((data / "expected.json").read_text()):
        image = cv2.imread(str(data / entry["file"]), cv2.IMREAD_COLOR)
        gray = np.clip(np.rint(luma(image[..., ::-1])), 0, 255).astype(np.uint8)
        text = entry["text"]
        also = {t for other in entry["also"] for t in (other, symbol_characters(other))}
        items.append((entry["file"], gray, {text, symbol_characters(text)}, also))
    return items


def _border(gray: np.ndarray, white: bool) -> dict:
    """warpAffine/warpPerspective border arguments: the image's edge replicated, or its white
    (95th percentile) where `white`."""
    if white:
        return {"borderMode": cv2.BORDER_CONSTANT, "borderValue": int(np.percentile(gray, 95))}
    return {"borderMode": cv2.BORDER_REPLICATE}


def tilted(gray: np.ndarray, degrees: float, white: bool = False) -> np.ndarray:
    """`gray` rotated by `degrees` about its centre on a canvas that holds all of it."""
    h, w = gray.shape
    M = cv2.getRotationMatrix2D((0.5 * (w - 1), 0.5 * (h - 1)), degrees, 1.0)
    c, s = abs(M[0, 0]), abs(M[0, 1])
    size = (int(np.ceil(w * c + h * s)), int(np.ceil(w * s + h * c)))
    M[:, 2] += 0.5 * (np.array(size) - [w, h])
    return cv2.warpAffine(gray, M, size, flags=cv2.INTER_LINEAR, **_border(gray, white))


def keystoned(gray: np.ndarray, top: float = KEYSTONE_TOP, white: bool = False) -> np.ndarray:
    """`gray` warped so that its top edge is `top` times as long as its bottom edge."""
    h, w = gray.shape
    inset = 0.5 * (1.0 - top) * w
    source = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    target = np.float32([[inset, 0], [w - inset, 0], [w, h], [0, h]])
    H = cv2.getPerspectiveTransform(source, target)
    return cv2.warpPerspective(gray, H, (w, h), flags=cv2.INTER_LINEAR, **_border(gray, white))


VARIANTS = {
    "as given": lambda g: g,
    "turned 90°": lambda g: np.ascontiguousarray(np.rot90(g, 1)),
    "turned 180°": lambda g: np.ascontiguousarray(np.rot90(g, 2)),
    "turned 270°": lambda g: np.ascontiguousarray(np.rot90(g, 3)),
    "tilted 30°": lambda g: tilted(g, TILT_DEG),
    "keystoned": keystoned,
    "tilted 30°, white canvas": lambda g: tilted(g, TILT_DEG, white=True),
    "keystoned, white canvas": lambda g: keystoned(g, white=True),
}


def ours(gray: np.ndarray) -> tuple[bool, list[str]]:
    reading = read_barcode(gray)
    return reading.found, [] if reading.decoded is None else [reading.decoded]


def zxing(gray: np.ndarray) -> tuple[bool, list[str]]:
    formats = zxingcpp.BarcodeFormat.Code39
    results = [r for r in zxingcpp.read_barcodes(gray, formats=formats) if r.valid]
    return bool(results), [r.text for r in results]


def opencv(gray: np.ndarray) -> tuple[bool, list[str]]:
    ok, texts, _, points = cv2.barcode.BarcodeDetector().detectAndDecodeWithType(gray)
    return points is not None and len(points) > 0, [t for t in texts if t]


READERS = {"ours": ours, "zxing-cpp": zxing}
if hasattr(cv2, "barcode"):
    READERS["OpenCV"] = opencv


def score(reader, items) -> dict[str, tuple[float, float, int]]:
    """Per variant: (found share, correct share, wrong count)."""
    table = {}
    for variant, transform in VARIANTS.items():
        found = correct = wrong = 0
        for _, gray, accepted, also in items:
            seen, texts = reader(transform(gray))
            found += seen
            correct += any(t in accepted for t in texts)
            wrong += any(t not in accepted and t not in also for t in texts)
        table[variant] = (found / len(items), correct / len(items), wrong)
    return table


def median_ms(items, frames: int) -> float:
    images = [g for _, g, _, _ in items if g.shape == (480, 640)]
    times = []
    for _ in range(frames):
        for gray in images:
            start = time.perf_counter()
            read_barcode(gray)
            times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA)
    parser.add_argument("--frames", type=int, default=3, help="timing passes over the 640×480 images")
    args = parser.parse_args()
    items = load(args.data)
    tables = {name: score(reader, items) for name, reader in READERS.items()}
    print(f"{len(items)} images; found / decoded correctly / wrong texts")
    print("| variant | " + " | ".join(tables) + " |")
    print("|---|" + "---|" * len(tables))
    for variant in VARIANTS:
        cells = [f"{100 * f:.0f} % / {100 * c:.0f} % / {w}"
                 for f, c, w in (t[variant] for t in tables.values())]
        print(f"| {variant} | " + " | ".join(cells) + " |")
    print(f"ours: median {median_ms(items, args.frames):.1f} ms per 640×480 image")


if __name__ == "__main__":
    main()
