"""Classification of Code 39 prints of unknown wide:narrow ratio, ink spread and stretch
(classifier module docstring, steps 5a-5d): exact strings built from the Code 39 module strings,
profiles drawn from them, and the real set read with candidates."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from dexter_drake.perception.barcodes import code39_pattern
from dexter_drake.perception.classifier import (
    UNREADABLE,
    estimate_print,
    interval_mse,
    match_intervals,
    print_edges,
    warped_mse,
)

TEXTS = ("MOROVIA", "ABC123", "165627")


def unknown(text: str):
    return dataclasses.replace(code39_pattern(text, module_mm=1.0, size_mm=200.0), print_known=False)


def printed(pattern, ratio: float, bias: float, warp: float = 0.0):
    """The interval string of `pattern` printed at `ratio`, `bias`, and stretched by
    x → x + warp·sin(πx) along its width."""
    edges, _ = print_edges(pattern, ratio, bias)
    edges = edges + warp * np.sin(np.pi * edges)
    return tuple((i % 2 == 0, float(w)) for i, w in enumerate(np.diff(edges)))


@pytest.mark.parametrize(("ratio", "bias"), [(2.0, 0.0), (2.4, 0.15), (3.0, -0.2), (2.7, 0.3)])
def test_ratio_and_bias_are_estimated_from_the_string_alone(ratio, bias):
    for text in TEXTS:
        estimate = estimate_print(printed(unknown(text), ratio, bias))
        assert estimate == pytest.approx((ratio, bias), abs=1e-9)


def test_the_true_text_fits_its_own_print_and_the_others_do_not():
    patterns = [unknown(t) for t in TEXTS]
    for pattern in patterns:
        seen = printed(pattern, 2.3, -0.1, warp=0.02)  # a drift of ~2 modules mid-symbol
        ratio, bias = estimate_print(seen)
        own = warped_mse(seen, pattern, ratio, bias)
        assert own < 0.06
        # The ideal 3:1 template, unstretched, is far off — as on the real set.
        assert interval_mse(seen, pattern) > 0.1
        for other in patterns:
            if other is not pattern:
                assert warped_mse(seen, other, ratio, bias) > 0.15


def _profile(intervals, width_px: float, samples_per_px: int = 4):
    """A blurred profile (white 200, bars 40) of an interval string `width_px` wide with 20 px
    quiet zones, from 1.5 px before its first bar to 1.5 px after its last: (profile, spacing)."""
    widths = np.array([w for _, w in intervals])
    edges = np.concatenate([[0.0], np.cumsum(widths)]) / widths.sum() * width_px
    quiet = 20.0
    x = np.arange(-quiet, width_px + quiet, 1.0 / samples_per_px)
    index = np.searchsorted(edges, x, side="right") - 1
    bar = (index >= 0) & (index < len(intervals)) & (index % 2 == 0)
    profile = np.where(bar, 40.0, 200.0).astype(np.float32)
    profile = cv2.GaussianBlur(profile[None, :], (0, 0), 0.9 * samples_per_px)[0]
    inset = int(quiet * samples_per_px) - int(1.5 * samples_per_px)
    return profile[inset: len(profile) - inset], 1.0 / samples_per_px


def test_match_intervals_picks_the_true_text_of_an_unknown_print():
    patterns = [unknown(t) for t in TEXTS]
    for pattern in patterns:
        profile, spacing = _profile(printed(pattern, 2.5, 0.1, warp=0.015), width_px=800.0)
        result = match_intervals(profile, spacing, patterns, px_per_period=16.0)
        assert result.readable and result.classified_as == pattern.name, result.mse
        assert 2.4 < result.wide_narrow < 2.6 and 0.05 < result.bar_bias < 0.15
        assert result.margin > 0.1


def test_blurred_prints_among_random_texts_are_never_a_wrong_pick():
    """Seeded random six-character texts, printed at random ratios, biases and stretches and
    blurred to ~2.5 px per period: the true text or no_match, never another candidate."""
    rng = np.random.default_rng(5)
    alphabet = list("0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ")
    correct = 0
    for _ in range(20):
        texts = ["".join(rng.choice(alphabet, 6)) for _ in range(3)]
        ratio, bias, warp = rng.uniform(2.0, 3.0), rng.uniform(-0.2, 0.2), rng.uniform(-0.01, 0.01)
        seen = printed(unknown(texts[0]), ratio, bias, warp)
        modules = print_edges(unknown(texts[0]), ratio, bias)[1]
        profile, spacing = _profile(seen, width_px=1.25 * modules)  # 2.5 px per narrow period
        result = match_intervals(profile, spacing, [unknown(t) for t in texts], 2.5)
        assert result.classified_as in (texts[0], UNREADABLE), (texts, result.mse)
        correct += result.classified_as == texts[0]
    assert correct >= 15
