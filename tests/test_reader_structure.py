"""Code 39's structure read from an interval string (perception/structure.py): every character of
python-barcode's Code 39 spelled back at any legal wide:narrow ratio, ink spread and direction;
other symbologies' strings are "other"; elements too fine to judge are "unresolved"."""

from __future__ import annotations

import barcode
import numpy as np
import pytest

from dexter_drake.perception.barcodes import code39_modules, intervals_from_modules
from dexter_drake.perception.structure import CODE39, OTHER, UNRESOLVED, code39_structure, spelled_text

EVERY = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ-. $/+%"


def _printed(text: str, ratio: float, bias: float) -> list[tuple[bool, float]]:
    """`text`'s Code 39 elements at `ratio`, bars grown by `bias` narrow modules, normalised."""
    widths = [(bar, (ratio if w > 2 else 1.0) + (bias if bar else -bias))
              for bar, w in intervals_from_modules(code39_modules(text), 1.0)]
    total = sum(w for _, w in widths)
    return [(bar, w / total) for bar, w in widths]


@pytest.mark.parametrize(("ratio", "bias"), [(3.0, 0.0), (2.0, 0.0), (2.5, 0.25), (2.2, -0.2)])
def test_every_character_is_spelled_back_both_ways(ratio, bias):
    for text in (EVERY, "A", "MOROVIA"):
        perceived = _printed(text, ratio, bias)
        assert code39_structure(perceived, 1000.0) == (CODE39, text)
        assert code39_structure(perceived[::-1], 1000.0) == (CODE39, text)  # upside down


def test_a_merged_element_or_a_lost_stop_is_not_code39():
    widths = [w for _, w in _printed("ROBOT", 3.0, 0.0)]
    merged = widths[:10] + [widths[10] + widths[11] + widths[12]] + widths[13:]
    assert spelled_text(merged) is None
    assert spelled_text(widths[:-10]) is None  # the stop character cut off
    assert spelled_text([1.0] * len(widths)) is None  # all one width: no wide elements


@pytest.mark.parametrize("kind", ["code128", "ean13", "itf", "codabar"])
def test_other_symbologies_are_other_when_resolved_and_unresolved_when_not(kind):
    data = {"code128": "HELLO123", "ean13": "590123412345", "itf": "1234567890", "codabar": "A1234567B"}
    modules = barcode.get_barcode_class(kind)(data[kind]).build()[0]
    intervals = intervals_from_modules(modules, 1.0)
    total = sum(w for _, w in intervals)
    perceived = [(bar, w / total) for bar, w in intervals]
    assert code39_structure(perceived, 3.0 * total) == (OTHER, None)  # 3 px per module
    assert code39_structure(perceived, 0.5 * total) == (UNRESOLVED, None)  # ½ px per module


def test_random_widths_are_never_code39():
    rng = np.random.default_rng(5)
    for n in (29, 39, 49, 59):
        for _ in range(200):
            assert spelled_text(rng.uniform(1.0, 3.0, n)) is None
