"""The reader's targets on its test sets (tests/reader_sets.py, tests/data/real_code39; measured
by scripts/benchmarks/reader_targets.py into docs/reader_sets.md):

- in every degradation class ours decodes at least as many prints as zxing-cpp on the same
  pixels, and never a wrong text;
- an image without Code 39 (other symbologies, gratings, blinds, brick, a ruler, text) is not found;
- with candidates that do not hold the printed text, nothing is accepted (≤ 1 % allowed: the
  measured is none), with one candidate as with two; with the true text among them it is chosen.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import reader_sets
import zxingcpp

from dexter_drake.perception.camera_model import luma
from dexter_drake.perception.decoder import symbol_characters
from dexter_drake.perception.reader import read_barcode

DATA = Path(__file__).parent / "data" / "real_code39"
ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ"


def _zxing(gray: np.ndarray) -> list[str]:
    return [r.text for r in zxingcpp.read_barcodes(gray, formats=zxingcpp.BarcodeFormat.Code39) if r.valid]


def test_the_sets_are_seeded_and_hold_what_they_say():
    first, again = reader_sets.degraded("noise 20", 2), reader_sets.degraded("noise 20", 2)
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a.image, b.image) and a.text == b.text
    assert first[0].image.shape == reader_sets.SHAPE and first[0].image.dtype == np.uint8
    low = reader_sets.degraded("contrast 20", 1)[0].image
    assert np.percentile(low, 99) - np.percentile(low, 1) < 40  # 20 grey levels and the noise of the card
    kinds = {s.name.split(" #")[0] for s in reader_sets.without_code39(1)}
    assert kinds == set(reader_sets.NONE_KINDS)


@pytest.mark.parametrize("kind", reader_sets.DEGRADATIONS)
def test_each_degradation_decodes_at_least_as_often_as_zxing_cpp_and_never_wrongly(kind):
    ours = theirs = 0
    for sample in reader_sets.degraded(kind):
        reading = read_barcode(sample.image)
        assert reading.decoded in (None, sample.text), (sample.name, reading.decoded)
        if reading.decoded is not None:
            assert reading.found and reading.readable
        ours += reading.decoded == sample.text
        theirs += sample.text in _zxing(sample.image)
    assert ours >= theirs, (ours, theirs)


def test_nothing_without_code39_is_found():
    found = [s.name for s in reader_sets.without_code39() if read_barcode(s.image).found]
    assert found == []


def _real():
    for entry in json.loads((DATA / "expected.json").read_text()):
        image = cv2.imread(str(DATA / entry["file"]), cv2.IMREAD_COLOR)
        gray = np.clip(np.rint(luma(image[..., ::-1])), 0, 255).astype(np.uint8)
        yield gray, symbol_characters(entry["text"])


@pytest.mark.parametrize("turns", [0, 1])
def test_candidates_without_the_printed_text_are_no_match_and_with_it_it_is_chosen(turns):
    from dexter_drake.app.commands.read import picture_pattern

    rng = np.random.default_rng(26 + turns)
    accepted, chosen, n = [], 0, 0
    for gray, text in _real():
        image = np.ascontiguousarray(np.rot90(gray, turns))
        others = ["".join(rng.choice(list(ALPHABET), len(text))) for _ in range(2)]
        for pool in (others, others[:1]):
            reading = read_barcode(image, tuple(picture_pattern(t) for t in pool))
            if reading.readable:
                accepted.append((text, reading.classified_as))
            assert reading.classified_as == "unreadable" or reading.classified_as in pool
        reading = read_barcode(image, tuple(picture_pattern(t) for t in [text, *others]))
        assert reading.classified_as in (text, "unreadable")
        chosen += reading.classified_as == text
        n += 1
    assert accepted == []
    assert chosen == n


def test_the_classifier_alone_rejects_a_random_single_candidate_and_keeps_the_true_one():
    """The interval classifier with the decoder's text left out (the scores `read_barcode` keeps):
    the open-set test is its own, not the decoder's."""
    from dexter_drake.app.commands.read import picture_pattern
    from dexter_drake.perception.classifier import FITTED_MAX_EXCESS

    rng = np.random.default_rng(7)
    true_excess, random_excess = [], []
    for gray, text in _real():
        distractor = "".join(rng.choice(list(ALPHABET), len(text)))
        for pool, into in (([text], true_excess), ([distractor], random_excess)):
            reading = read_barcode(gray, tuple(picture_pattern(t) for t in pool))
            if np.isfinite(reading.excess):
                into.append(reading.excess)
    assert len(true_excess) >= 28 and len(random_excess) >= 28
    assert np.percentile(true_excess, 90) <= FITTED_MAX_EXCESS < min(random_excess)


def test_a_candidate_one_character_off_the_print_fails_the_character_test():
    """The classifier alone (its scores, the decoder's text left out): the text printed with one
    character changed has a small excess over the best text, but its changed character fails."""
    from dexter_drake.app.commands.read import picture_pattern
    from dexter_drake.perception.classifier import FITTED_MAX_CHARACTER_EXCESS

    rng = np.random.default_rng(11)
    worst = []
    for gray, text in _real():
        k = int(rng.integers(len(text)))
        near = text[:k] + rng.choice([c for c in ALPHABET if c != text[k]]) + text[k + 1:]
        reading = read_barcode(gray, (picture_pattern(near),))
        assert reading.classified_as == "unreadable" and reading.reason == "no_match"
        if np.isfinite(reading.character_excess):
            worst.append(reading.character_excess)
    passed = sum(w <= FITTED_MAX_CHARACTER_EXCESS for w in worst)
    assert len(worst) >= 28 and passed <= 1, sorted(worst)[:3]  # a near miss may pass: reader_sets.md
