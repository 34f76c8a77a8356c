"""The patterns of Fig. 9 / Table I: Code 39 from python-barcode, exact textures, the quad."""

import barcode.codex
import cv2
import numpy as np
import pytest

from dexter_drake.perception.barcodes import (
    FREQUENCY_CLASSES,
    PAPER_PERIOD_MM,
    Pattern,
    candidates,
    class_square_mm,
    code39_modules,
    code39_pattern,
    pattern_by_name,
    pattern_names,
    random_bar_pattern,
    texture_image,
    write_textured_quad,
)


def modules_of(pattern: Pattern) -> str:
    return "".join(
        ("1" if is_bar else "0") * round(width / pattern.module_mm)
        for is_bar, width in pattern.intervals
    )


@pytest.mark.parametrize("text", ["A", "B", "C", "ROBOT", "DEXTER", "AMHERST", "HELLO-42 $/+%."])
def test_code39_intervals_are_python_barcodes_modules(text):
    expected = barcode.codex.Code39(text, add_checksum=False).build()[0]
    pattern = code39_pattern(text, module_mm=0.25, size_mm=200.0)
    assert modules_of(pattern) == expected == code39_modules(text)
    assert pattern.period_mm == 0.5 and pattern.text == text.upper()


def test_module_counts_and_the_paper_square():
    # docs/models.md said AMHERST is 111 modules: python-barcode (wide = 3) gives 143; ROBOT is 111.
    assert [len(code39_modules(t)) for t in ("ROBOT", "DEXTER", "AMHERST")] == [111, 127, 143]
    for text in ("ROBOT", "DEXTER", "AMHERST"):
        with pytest.raises(ValueError, match="does not fit 100 mm"):
            code39_pattern(text, module_mm=1.0, size_mm=100.0)
    with pytest.raises(ValueError, match="does not fit"):
        candidates("high", size_mm=100.0)
    assert class_square_mm("high") == 170.0 and class_square_mm("medium") == 180.0


def test_classes_keep_table_one_periods_and_fit_their_square():
    for frequency_class in FREQUENCY_CLASSES:
        patterns = candidates(frequency_class)
        assert len(patterns) == 3 and len({p.name for p in patterns}) == 3
        for p in patterns:
            assert p.period_mm == PAPER_PERIOD_MM[frequency_class]
            assert p.frequency_class == frequency_class
            assert p.printed_width_mm <= p.size_mm and p.quiet_zone_mm > 0
            bars = [w for is_bar, w in p.intervals if is_bar]
            spaces = [w for is_bar, w in p.intervals if not is_bar]
            assert min(bars) + min(spaces) == pytest.approx(p.period_mm)
            assert p.intervals[0][0] and p.intervals[-1][0]


def test_fit_to_square_shrinks_the_module():
    pattern = code39_pattern("AMHERST", size_mm=100.0)
    assert pattern.module_mm == pytest.approx(0.6)
    assert pattern.printed_width_mm + 20 * pattern.module_mm <= 100.0


def test_custom_text_and_invalid_characters():
    assert pattern_by_name("robot").text == "ROBOT"
    custom = code39_pattern("dexter 2006", module_mm=0.5, size_mm=120.0)
    assert custom.text == "DEXTER 2006" and custom.frequency_class == "custom"
    with pytest.raises(ValueError, match="'#'"):
        code39_pattern("AB#C", module_mm=0.5)
    with pytest.raises(ValueError, match="'\\*'"):
        code39_modules("A*B")
    with pytest.raises(ValueError, match="empty"):
        code39_modules("")


def test_low_patterns_are_seeded_and_distinct():
    assert random_bar_pattern(7) == random_bar_pattern(7)
    assert random_bar_pattern(7).intervals != random_bar_pattern(8).intervals
    low = candidates("low")
    assert low == candidates("low")
    u = np.linspace(0, 1, 999)
    for i in range(3):
        for j in range(i):
            assert np.mean(np.abs(low[i].bar_function(u) - low[j].bar_function(u))) > 0.15


def test_names():
    expected = ("LOW-1", "LOW-2", "LOW-3", "A", "B", "C", "ROBOT", "DEXTER", "AMHERST")
    assert pattern_names() == expected
    for name in pattern_names():
        assert pattern_by_name(name).name == name
    with pytest.raises(ValueError, match="no pattern named"):
        pattern_by_name("ZEBRA")


def runs(row: np.ndarray) -> list[tuple[bool, int]]:
    flips = np.flatnonzero(row[1:] != row[:-1]) + 1
    bounds = np.concatenate([[0], flips, [len(row)]])
    return [(bool(row[a] == 0), int(b - a)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


@pytest.mark.parametrize("name", pattern_names())
def test_textures_have_exact_module_widths(name):
    pattern = pattern_by_name(name)
    image = texture_image(pattern, px_per_mm=10)
    side = round(pattern.size_mm * 10)
    assert image.shape == (side, side) and image.dtype == np.uint8
    assert set(np.unique(image)) == {0, 255}
    quiet = round(pattern.quiet_zone_mm * 10)
    expected = [(False, quiet)] + [(b, round(w * 10)) for b, w in pattern.intervals]
    expected += [(False, side - quiet - round(pattern.printed_width_mm * 10))]
    assert runs(image[side // 2]) == expected
    assert (image[0] == 255).all() and (image[-1] == 255).all()  # white margin above and below


def test_texture_refuses_fractional_pixels():
    with pytest.raises(ValueError, match="not whole"):
        texture_image(pattern_by_name("ROBOT"), px_per_mm=2.5)


def test_textured_quad(tmp_path):
    pattern = pattern_by_name("ROBOT")
    obj = write_textured_quad(pattern, tmp_path)
    assert obj.name == "barcode_robot.obj"
    text = obj.read_text()
    vertices = np.array([[float(x) for x in line.split()[1:]] for line in text.splitlines()
                         if line.startswith("v ")])
    assert np.allclose(np.abs(vertices[:, :2]), pattern.size_mm / 2000)
    assert np.all(vertices[:, 2] == 0)
    assert "vn 0 0 1" in text and "mtllib barcode_robot.mtl" in text
    assert "map_Kd barcode_robot.png" in (tmp_path / "barcode_robot.mtl").read_text()
    png = cv2.imread(str(tmp_path / "barcode_robot.png"), cv2.IMREAD_GRAYSCALE)
    assert np.array_equal(png, texture_image(pattern))


@pytest.mark.parametrize("text", ["Q", "DRAKE", "GRUPEN", "HELLO 42", "ZZZZZZZZ"])
def test_any_text_up_to_8_characters_fills_the_label_with_its_quiet_zone(text):
    from dexter_drake.perception.barcodes import (
        CODE39_QUIET_MODULES,
        MAX_LABEL_MM,
        MIN_MODULE_MM,
        MODULE_STEP_MM,
        label_pattern,
        texture_image,
    )

    pattern = label_pattern(text)
    assert pattern.size_mm == MAX_LABEL_MM and pattern.module_mm >= MIN_MODULE_MM
    assert pattern.quiet_zone_mm >= CODE39_QUIET_MODULES * pattern.module_mm - 1e-9
    # The next module step would not fit: the module is chosen from the text's length.
    wider = pattern.module_mm + MODULE_STEP_MM
    assert (len(code39_modules(text)) + 2 * CODE39_QUIET_MODULES) * wider > MAX_LABEL_MM
    assert pattern.period_mm == 2 * pattern.module_mm
    texture_image(pattern)  # every element a whole number of texture pixels


def test_a_text_too_long_is_refused_with_the_longest_that_fits():
    from dexter_drake.perception.barcodes import label_pattern, max_text_length

    assert max_text_length() == 8
    with pytest.raises(ValueError, match="9 characters: at most 8 fit"):
        label_pattern("ABCDEFGHI")
    # A label shares its module with the texts it is classified among: the longest decides.
    assert label_pattern("DRAKE", ["GRUPEN"]).module_mm == label_pattern("GRUPEN").module_mm
    with pytest.raises(ValueError, match="at most 8"):
        label_pattern("DRAKE", ["DEXTERDRAKE"])
