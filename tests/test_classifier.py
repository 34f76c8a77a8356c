"""Sec. VI-C classification and decoding on exact synthetic views (Table I's f = 837 px)."""

import numpy as np
import pytest

from dexter_drake.perception.barcodes import (
    candidates,
    label_pattern,
    pattern_by_name,
    pattern_names,
    texture_image,
)
from dexter_drake.perception.camera_model import (
    IDEAL_CAMERA,
    CameraModel,
    apply_camera_model,
    sigma_from_tv_lines,
)
from dexter_drake.perception.classifier import (
    UNREADABLE,
    classify_barcode,
    interval_mse,
    scanline_from_corners,
)
from dexter_drake.perception.decoder import decode_code39, symbol_characters
from dexter_drake.perception.synthetic import synthesize_view

CLOSE_ENOUGH_M = {"low": 1.0, "medium": 0.75, "high": 0.5}  # Fig. 10's acute stage for each


def classify(view, frequency_class, **kwargs):
    return classify_barcode(view.image, candidates(frequency_class), *view.scanline_px, **kwargs)


def test_camera_model_is_physical_and_deterministic():
    model = CameraModel()
    assert 0.8 < model.sigma_x_px < 1.0  # 400 TVL/PH at 5 % MTF, pixel aperture removed
    assert sigma_from_tv_lines(332) > sigma_from_tv_lines(440)  # 4.2 MHz broadcast is blurrier
    image = np.full((48, 64, 3), 128.0)
    image[:, 32:] = 20.0
    a, b = apply_camera_model(image, model, 3), apply_camera_model(image, model, 3)
    assert a.dtype == np.uint8 and a.shape == image.shape and np.array_equal(a, b)
    assert not np.array_equal(a, apply_camera_model(image, model, 4))
    assert np.array_equal(apply_camera_model(image, IDEAL_CAMERA, 0), image.astype(np.uint8))
    assert 0.5 < np.std(a[:, :20].astype(float)) < 3.0  # ~1 DN read + ~1 DN shot at 128 DN


@pytest.mark.parametrize("name", pattern_names())
def test_all_nine_are_classified_close_up(name):
    pattern = pattern_by_name(name)
    for seed in range(3):
        view = synthesize_view(pattern, CLOSE_ENOUGH_M[pattern.frequency_class], rng=seed)
        result = classify(view, pattern.frequency_class)
        assert result.readable and result.classified_as == name, result
        others = [mse for other, mse in result.mse.items() if other != name]
        assert result.margin > 0.02 and result.mse[name] < 0.5 * min(others)


def test_ideal_view_reproduces_the_interval_string():
    pattern = pattern_by_name("DEXTER")
    view = synthesize_view(pattern, 0.3, camera=None)
    result = classify(view, "high")
    assert result.classified_as == "DEXTER" and result.mse["DEXTER"] < 0.02
    assert len(result.perceived) == len(pattern.intervals)
    assert interval_mse(pattern.intervals, pattern) == 0.0


def test_pixels_per_period_is_table_one():
    view = synthesize_view(pattern_by_name("ROBOT"), 1.0)
    result = classify(view, "high")
    assert result.px_per_period == pytest.approx(837 * 2 / 1000)  # 1.67 in Table I


def test_high_class_at_one_metre_is_unreadable_not_guessed():
    for name in ("ROBOT", "DEXTER", "AMHERST"):
        result = classify(synthesize_view(pattern_by_name(name), 1.0), "high")
        assert result.classified_as == UNREADABLE and not result.readable
        assert result.reason == "below_nyquist" and result.mse == {}


def test_out_of_view_is_unreadable():
    pattern = pattern_by_name("LOW-2")
    view = synthesize_view(pattern, 1.0, center_px=(600.0, 240.0))  # right edge off the image
    result = classify(view, "low")
    assert result.classified_as == UNREADABLE and result.reason == "out_of_view"
    start, end = scanline_from_corners(view.corners_px)
    assert np.allclose(start, view.scanline_px[0]) and np.allclose(end, view.scanline_px[1])


def test_blank_view_has_too_little_contrast():
    view = synthesize_view(pattern_by_name("A"), 0.75)
    blank = np.full_like(view.image, 200)
    result = classify_barcode(blank, candidates("medium"), *view.scanline_px)
    assert result.reason == "low_contrast" and result.classified_as == UNREADABLE


def test_wrong_class_does_not_match():
    view = synthesize_view(pattern_by_name("LOW-1"), 0.5)
    result = classify(view, "medium")
    assert not result.readable and result.reason in ("too_few_transitions", "no_match")


@pytest.mark.parametrize("text", ["ROBOT", "DEXTER", "AMHERST"])
def test_zxing_reads_high_patterns_at_45_cm(text):
    view = synthesize_view(pattern_by_name(text), 0.45)
    assert decode_code39(view.image) == text
    u0, v0 = view.corners_px.min(axis=0)
    u1, v1 = view.corners_px.max(axis=0)
    assert decode_code39(view.image, (u0, v0, u1, v1)) == text


def test_zxing_fails_rather_than_guesses_at_one_metre():
    assert decode_code39(synthesize_view(pattern_by_name("AMHERST"), 1.0).image) is None
    assert decode_code39(synthesize_view(pattern_by_name("B"), 1.0).image) == "B"


@pytest.mark.parametrize("text", ["%L17BSF", "+RVQC3", "$A", "A/B", "2-0ID%S+", "ROBOT"])
def test_decoder_returns_the_printed_symbol_characters_not_full_ascii(text):
    """zxing-cpp reads `%L`, `+R`, `$A`, `/B` as full-ASCII escapes (a backslash, "r", SOH, a
    quote); the labels print plain Code 39, so the decoder gives back the characters printed."""
    pattern = label_pattern(text)
    assert decode_code39(texture_image(pattern, px_per_mm=10.0)) == text
    assert symbol_characters("\\17BSF") == "%L17BSF" and symbol_characters("rVQC3") == "+RVQC3"
