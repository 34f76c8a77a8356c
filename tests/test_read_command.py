"""`dexter-drake read` on one image and on several: the text blocks, the JSON object or list, the
exit codes (0 something read in every image, 1 in any nothing read, 2 bad input before any image
is read)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from dexter_drake.app.cli import main

IMAGE = Path(__file__).parent / "data" / "real_code39" / "zxing-code39-1-3.png"  # "MOROVIA", decoded
SIMULATED = Path(__file__).parent / "data" / "robot_seed1_manipulable_left.png"  # "ROBOT", too fine to decode


@pytest.fixture
def blank(tmp_path) -> Path:
    path = tmp_path / "blank.png"
    cv2.imwrite(str(path), np.full((120, 160), 200, np.uint8))
    return path


def test_one_image_prints_one_block_and_the_json_object_without_a_path(capsys):
    assert main(["read", str(IMAGE)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"{IMAGE}: barcode of ") and len(lines) == 2
    assert main(["read", str(IMAGE), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data, dict) and "path" not in data and data["found"] is True


def test_several_images_print_a_block_each_headed_by_its_path(capsys, blank):
    assert main(["read", str(IMAGE), str(blank), str(IMAGE)]) == 1  # the blank image has none
    lines = capsys.readouterr().out.splitlines()
    headed = [line for line in lines if not line.startswith(" ")]
    assert headed[0].startswith(f"{IMAGE}: barcode of ")
    assert headed[1] == f"{blank}: no barcode found"
    assert headed[2].startswith(f"{IMAGE}: barcode of ")
    assert main(["read", str(IMAGE), str(IMAGE)]) == 0


def test_several_images_as_json_are_a_list_of_the_single_objects_with_their_paths(capsys, blank):
    assert main(["read", str(IMAGE), "--json"]) == 0
    single = json.loads(capsys.readouterr().out)
    assert main(["read", str(IMAGE), str(blank), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert [d["path"] for d in data] == [str(IMAGE), str(blank)]
    assert {k: v for k, v in data[0].items() if k != "path"} == single
    assert data[1]["found"] is False and data[1]["corners_px"] is None


def test_a_missing_or_unreadable_file_among_several_is_one_line_and_exit_2(capsys, tmp_path):
    text = tmp_path / "note.txt"
    text.write_text("not an image")
    for bad in (tmp_path / "missing.png", text):
        assert main(["read", str(IMAGE), str(bad), "--json"]) == 2
        captured = capsys.readouterr()
        assert captured.out == ""  # nothing read
        assert captured.err.strip().splitlines() == [captured.err.strip()] and str(bad) in captured.err


def test_version(capsys):
    import dexter_drake

    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"dexter-drake {dexter_drake.__version__}\n"


REAL = Path(__file__).parent / "data" / "real_code39" / "zxingcpp-code39-2-wide.png"  # "Aa-1234"


def test_candidates_are_any_code39_texts_of_any_length_full_ascii_or_starting_with_a_dash(capsys):
    assert main(["read", str(REAL), "--candidates", "Aa-1234,12ab,Extended !?*#", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["classified_as"] == "Aa-1234" and data["readable"]
    assert main(["read", str(REAL), "--candidates", "-12345678,ABCDEFGHIJKLMNOP,TEST-SHEET", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert set(data["mse"]) == {"-12345678", "ABCDEFGHIJKLMNOP", "TEST-SHEET"}
    assert data["classified_as"] == "unreadable"  # none of them is the symbol's text


def test_the_pictures_wide_narrow_ratio_and_ink_spread_are_estimated_and_reported(capsys):
    """zxing's code39-1/4.png ("ABC123") is a clean rendering at 2.2:1 with bars 0.2 narrow module
    thinner and spaces as much wider (a least-squares fit of its element widths: 2.19, −0.19, no
    residual); the classifier reads both off the image."""
    path = Path(__file__).parent / "data" / "real_code39" / "zxing-code39-1-4.png"
    assert main(["read", str(path), "--candidates", "ABC123,PJVGD2,GNRU7L", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["classified_as"] == "ABC123" and data["readable"]
    assert data["wide_narrow"] == pytest.approx(2.2, abs=0.05)
    assert data["bar_bias"] == pytest.approx(-0.2, abs=0.05)
    assert data["mse"]["ABC123"] < 0.01 < 0.2 < min(data["mse"]["PJVGD2"], data["mse"]["GNRU7L"])


def test_a_candidate_no_code39_encodes_is_one_line_and_exit_2(capsys):
    assert main(["read", str(REAL), "--candidates", "ROBOT,\u00e9"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "not valid in Code 39" in captured.err


TWO = Path(__file__).parent / "data" / "real_code39" / "zxing-code39-3-08.png"  # 165340 and a cut-off one


def test_all_reads_every_symbol_and_the_default_fields_stay_the_best_ones(capsys, blank):
    assert main(["read", str(TWO), "--json"]) == 0
    single = json.loads(capsys.readouterr().out)
    assert single["decoded"] == "165340" and "symbols" not in single
    assert main(["read", str(TWO), "--all", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {k: v for k, v in data.items() if k != "symbols"} == single
    assert data["symbols"][0] == single
    assert [s["decoded"] for s in data["symbols"]][:2] == ["165340", "001EC9476B0A"]
    assert main(["read", str(blank), "--all", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["symbols"] == []


EXTENDED = Path(__file__).parent / "data" / "real_code39" / "zxing-code39-2-1.png"  # "Extended !?*#"


def test_full_ascii_reports_the_extended_reading_beside_the_symbol_characters(capsys):
    assert main(["read", str(EXTENDED), "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert "decoded_full_ascii" not in plain
    assert main(["read", str(EXTENDED), "--json", "--full-ascii"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["decoded"] == plain["decoded"] == "E+X+T+E+N+D+E+D /A%J/J/C"
    assert data["decoded_full_ascii"] == "Extended !?*#"
    assert main(["read", str(EXTENDED), "--full-ascii"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1] == "  full ASCII: 'Extended !?*#'"


PLAIN = Path(__file__).parent / "data" / "real_code39" / "zxing-code39-1-3.png"  # "MOROVIA"


def test_full_ascii_adds_no_line_where_the_readings_agree_and_null_where_nothing_decoded(capsys, blank):
    assert main(["read", str(PLAIN), "--full-ascii"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2
    assert main(["read", str(PLAIN), str(blank), "--json", "--full-ascii", "--all"]) == 1
    found, none = json.loads(capsys.readouterr().out)
    assert found["decoded_full_ascii"] == found["decoded"] == "MOROVIA"
    assert all(s["decoded_full_ascii"] == s["decoded"] for s in found["symbols"])
    assert none["decoded_full_ascii"] is None and none["symbols"] == []


def test_bars_too_fine_to_decode_are_unresolved_without_candidates_and_classified_with_them(capsys):
    """The simulated camera's "ROBOT" at the manipulable stage: no decoder reads it and its narrow
    bars and spaces are blurred together, so alone it is "unresolved" (exit 1, no barcode claimed);
    among candidates the interval classifier reads it (exit 0)."""
    assert main(["read", str(SIMULATED), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["found"] is False and data["reason"] == "unresolved" and data["decoded"] is None
    assert main(["read", str(SIMULATED)]) == 1
    assert capsys.readouterr().out == f"{SIMULATED}: bars too fine to resolve, no Code 39 symbol read\n"
    assert main(["read", str(SIMULATED), "--candidates", "ROBOT,DEXTER,AMHERST", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["found"] and data["classified_as"] == "ROBOT" and data["decoded"] is None


def test_a_decoded_text_that_is_no_candidate_is_no_match_and_exit_1(capsys):
    assert main(["read", str(IMAGE), "--candidates", "MOROVIB", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["decoded"] == "MOROVIA" and data["classified_as"] == "unreadable"
    assert data["reason"] == "no_match" and not data["readable"]
    assert main(["read", str(IMAGE), "--candidates", "ABC,MOROVIA", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["classified_as"] == "MOROVIA"
