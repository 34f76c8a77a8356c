"""The pixels-only reader on real Code 39 images (tests/data/real_code39: photographs, scans and
screenshots from zxing's and zxing-cpp's test suites, SOURCES.md): as given, turned 90°, 180° and
270°, tilted 30° in the image plane and keystoned (the top edge warped to 75 % of the bottom
edge's length), the variants scripts/benchmarks/reader.py makes. Each variant must decode at
least the share measured with that script, and no reading may be a wrong text."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from dexter_drake.perception.camera_model import luma
from dexter_drake.perception.decoder import symbol_characters
from dexter_drake.perception.reader import read_barcode

DATA = Path(__file__).parent / "data" / "real_code39"
ENTRIES = json.loads((DATA / "expected.json").read_text())

# Decoded correctly, of the 30 images (measured: 30 as given and turned, 26 tilted, 25 keystoned).
MIN_CORRECT = {0: 30, 1: 30, 2: 30, 3: 30, "tilted": 26, "keystoned": 25}


def _gray(entry) -> np.ndarray:
    image = cv2.imread(str(DATA / entry["file"]), cv2.IMREAD_COLOR)
    return np.clip(np.rint(luma(image[..., ::-1])), 0, 255).astype(np.uint8)


def _tilted(gray: np.ndarray, degrees: float = 30.0) -> np.ndarray:
    h, w = gray.shape
    M = cv2.getRotationMatrix2D((0.5 * (w - 1), 0.5 * (h - 1)), degrees, 1.0)
    c, s = abs(M[0, 0]), abs(M[0, 1])
    size = (int(np.ceil(w * c + h * s)), int(np.ceil(w * s + h * c)))
    M[:, 2] += 0.5 * (np.array(size) - [w, h])
    return cv2.warpAffine(gray, M, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def test_the_set_is_the_one_its_sources_describe():
    sources = (DATA / "SOURCES.md").read_text()
    assert len(ENTRIES) == 30
    for entry in ENTRIES:
        assert (DATA / entry["file"]).is_file() and f"`{entry['file']}`" in sources
    assert (DATA / "LICENSE-Apache-2.0.txt").is_file()


def _keystoned(gray: np.ndarray, top: float = 0.75) -> np.ndarray:
    h, w = gray.shape
    inset = 0.5 * (1.0 - top) * w
    H = cv2.getPerspectiveTransform(np.float32([[0, 0], [w, 0], [w, h], [0, h]]),
                                    np.float32([[inset, 0], [w - inset, 0], [w, h], [0, h]]))
    return cv2.warpPerspective(gray, H, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def _variant(gray: np.ndarray, variant) -> np.ndarray:
    """`gray` tilted, keystoned, or turned `variant` quarter turns."""
    if variant == "tilted":
        return _tilted(gray)
    if variant == "keystoned":
        return _keystoned(gray)
    return np.ascontiguousarray(np.rot90(gray, variant))


@pytest.mark.parametrize("variant", list(MIN_CORRECT))
def test_real_images_decode_as_often_as_measured_and_never_to_a_wrong_text(variant):
    correct, wrong = 0, []
    for entry in ENTRIES:
        reading = read_barcode(_variant(_gray(entry), variant))
        accepted = {entry["text"], symbol_characters(entry["text"])}
        others = {t for o in entry["also"] for t in (o, symbol_characters(o))}
        if reading.decoded in accepted:
            correct += 1
        elif reading.decoded is not None and reading.decoded not in others:
            wrong.append((entry["file"], reading.decoded))
        if reading.decoded is not None:
            assert reading.found and reading.corners_px.shape == (4, 2)
    assert not wrong
    assert correct >= MIN_CORRECT[variant], correct


# Classified correctly among the true text and two seeded random texts of its length, of the 30
# (measured: 29 as given and turned 90°, 24 tilted, 27 keystoned; the rest "no_match" or
# "out_of_view", never another candidate).
MIN_CLASSIFIED = {0: 29, 1: 29, "tilted": 24, "keystoned": 27}
ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ"


@pytest.mark.parametrize("variant", list(MIN_CLASSIFIED))
def test_real_prints_are_classified_among_candidates_and_never_as_another(variant):
    from dexter_drake.app.commands.read import picture_pattern

    correct = 0
    for entry in ENTRIES:
        gray = _variant(_gray(entry), variant)
        symbols = symbol_characters(entry["text"])
        rng = np.random.default_rng(len(symbols))
        others = ["".join(rng.choice(list(ALPHABET), len(symbols))) for _ in range(2)]
        pool = tuple(picture_pattern(t) for t in [symbols, *others])
        reading = read_barcode(gray, pool)
        assert reading.classified_as in (symbols, "unreadable"), (entry["file"], reading.mse)
        correct += reading.classified_as == symbols
    assert correct >= MIN_CLASSIFIED[variant], correct


def test_full_ascii_text_reads_every_ascii_character_back_from_its_symbol_characters():
    from dexter_drake.perception.decoder import full_ascii_text, symbol_characters

    every = "".join(map(chr, range(128)))
    assert full_ascii_text(symbol_characters(every)) == every
    assert full_ascii_text("E+X+T+E+N+D+E+D /A%J/J/C") == "Extended !?*#"
    assert full_ascii_text("/M/N/Z%X%Y%Z") == "-.:\x7f\x7f\x7f"  # the second spellings
    assert full_ascii_text("MOROVIA") == "MOROVIA"
    for plain_only in ("A$", "$5", "%%", "+-", "/P"):  # a shift with no pair: plain Code 39 only
        assert full_ascii_text(plain_only) is None
