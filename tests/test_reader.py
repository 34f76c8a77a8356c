"""The pixels-only barcode reader (perception/reader.py): rendered views at every stage of the
inspection, the same view shifted and rotated, a view without a label, a python-barcode Code 39
image in perspective and half in shadow, and `dexter-drake read`."""

from __future__ import annotations

import io
import json
from pathlib import Path

import barcode
import cv2
import numpy as np
import pytest
from barcode.writer import ImageWriter

from dexter_drake.app.cli import main
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import build_station
from dexter_drake.dexter.vision import barcode_corners_px, camera_pose, capture_stereo
from dexter_drake.perception.barcodes import candidates, label_pattern
from dexter_drake.perception.reader import read_barcode
from dexter_drake.phases.inspection import STAGES, recorded_inspection

# One worker runs the modules that share `recorded_inspection` (a per-process cache): see
# pyproject.toml's --dist loadgroup.
pytestmark = pytest.mark.xdist_group("recorded_inspection")


CORNER_TOLERANCE_PX = 1.5  # measured: ≤ 1.05 px on the rendered views (README)


def _render(**fields):
    station = build_station(Scenario(cameras=True, **fields))
    context = station.create_context()
    left, _ = capture_stereo(station, context)
    return station, context, left


@pytest.fixture(scope="module")
def medium_view():
    """The "A" label on the table (5.5 px per period): its left image and true bar corners."""
    station, context, left = _render(barcode="A")
    X_WB = station.plant.EvalBodyPoseInWorld(station.plant.GetMyContextFromRoot(context), station.box)
    return left, barcode_corners_px(camera_pose(station, context, "left_camera"), X_WB, station.label)


@pytest.mark.slow
def test_inspection_reads_every_stage_from_pixels_where_the_robot_believes_the_label_is():
    report, _ = recorded_inspection("ROBOT", 0)
    stages = {s["name"]: s for s in report["stages"]}
    assert list(stages) == list(STAGES)
    for s in stages.values():
        assert s["found"] and s["searched"] == "prior", s
        assert s["corner_error_px"] < CORNER_TOLERANCE_PX, s
        assert s["label_position_error_m"] < 0.01  # the belief: stereo, then the grasp-time estimate
        assert len(s["corners_px"]) == 4
    assert stages["table"]["reason"] == "below_nyquist"  # 1.8 px per period: not resolvable
    for name in ("manipulable", "acute"):  # ≥ 2 px per period: classified
        assert stages[name]["classified_as"] == "ROBOT" and stages[name]["px_per_period"] >= 2.0


def test_found_corners_move_with_the_image_shifted_and_rotated(medium_view):
    image, truth = medium_view
    reading = read_barcode(image, candidates("medium"))
    assert reading.found and reading.classified_as == "A"
    assert np.max(np.linalg.norm(reading.corners_px - truth, axis=1)) < CORNER_TOLERANCE_PX
    for angle_deg, shift in ((0.0, (-41.3, 23.6)), (12.0, (-15.0, 10.0)), (-20.0, (25.0, -5.0))):
        A = cv2.getRotationMatrix2D((319.5, 239.5), angle_deg, 1.0)
        A[:, 2] += shift
        moved = cv2.warpAffine(image, A, (640, 480), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        expected = truth @ A[:, :2].T + A[:, 2]
        result = read_barcode(moved, candidates("medium"))
        assert result.found and result.classified_as == "A", (angle_deg, result.reason)
        assert np.max(np.linalg.norm(result.corners_px - expected, axis=1)) < CORNER_TOLERANCE_PX, angle_deg


def test_an_image_without_a_label_is_not_found():
    _, _, empty = _render(box=False)  # the table and the arms, no box
    for image in (empty, np.full((480, 640, 3), 128, np.uint8)):
        reading = read_barcode(image, candidates("high"))
        assert not reading.found and reading.reason == "not_found"
        assert reading.classified_as == "unreadable" and reading.corners_px is None


def _python_barcode_in_perspective(shadow: bool = True):
    """python-barcode's Code 39 "ROBOT" PNG warped onto a plane in perspective (and a penumbra
    shadow over its right half): the image and the bars' true corners."""
    buffer = io.BytesIO()
    barcode.codex.Code39("ROBOT", writer=ImageWriter(), add_checksum=False).write(
        buffer, {"module_width": 0.25, "dpi": 200, "module_height": 12.0, "quiet_zone": 6.0})
    source = cv2.imdecode(np.frombuffer(buffer.getvalue(), np.uint8), cv2.IMREAD_GRAYSCALE)
    dark = source < 128
    middle = int(np.argmax(dark.sum(axis=1)))
    rows = np.flatnonzero((dark == dark[middle]).mean(axis=1) > 0.99)  # the bars, not the text
    columns = np.flatnonzero(dark[middle])
    quad = np.array([[columns[0], rows[0]], [columns[-1] + 1, rows[0]],
                     [columns[-1] + 1, rows[-1] + 1], [columns[0], rows[-1] + 1]], np.float32) - 0.5
    h, w = source.shape
    H = cv2.getPerspectiveTransform(np.float32([[0, 0], [w, 0], [w, h], [0, h]]),
                                    np.float32([[120, 90], [520, 130], [505, 330], [140, 380]]))
    image = cv2.warpPerspective(source, H, (640, 480), flags=cv2.INTER_AREA, borderValue=90).astype(float)
    if shadow:
        image *= np.interp(np.arange(640), [300, 360], [1.0, 0.5])[None, :]
    image += np.random.default_rng(0).normal(0.0, 2.0, image.shape)
    return np.clip(image, 0, 255).astype(np.uint8), cv2.perspectiveTransform(quad[None], H)[0]


def test_a_python_barcode_image_in_perspective_and_shadow_is_found_classified_and_decoded():
    image, truth = _python_barcode_in_perspective()
    reading = read_barcode(image, [label_pattern(n) for n in ("ROBOT", "DEXTER", "AMHERST")])
    assert reading.found and reading.classified_as == "ROBOT" and reading.decoded == "ROBOT"
    assert np.max(np.linalg.norm(reading.corners_px - truth, axis=1)) < CORNER_TOLERANCE_PX


def test_read_command_exit_codes_and_json(tmp_path, capsys, medium_view):
    image, _ = _python_barcode_in_perspective(shadow=False)
    found, empty, text = tmp_path / "code39.png", tmp_path / "blank.png", tmp_path / "note.txt"
    cv2.imwrite(str(found), image)
    cv2.imwrite(str(empty), np.full((120, 160), 200, np.uint8))
    text.write_text("not an image")
    assert main(["read", str(found), "--candidates", "ROBOT,DEXTER,AMHERST", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"found", "corners_px", "px_per_period", "classified_as", "decoded",
                         "readable", "reason"}
    assert data["found"] and data["classified_as"] == "ROBOT" and data["decoded"] == "ROBOT"
    assert len(data["corners_px"]) == 4 and data["px_per_period"] > 2.0
    assert main(["read", str(found), "--json"]) == 0  # no candidates: decoded, not classified
    data = json.loads(capsys.readouterr().out)
    assert data["classified_as"] is None and data["decoded"] == "ROBOT" and data["readable"]
    assert main(["read", str(empty), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["found"] is False and data["corners_px"] is None
    for args in ([str(tmp_path / "missing.png")], [str(text)], [str(found), "--candidates", " , "]):
        assert main(["read", *args]) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_the_edge_walk_does_not_run_into_the_hand_beside_the_label():
    """Fig. 10's seed-1 "ROBOT" read at the manipulable stage (left image, sensor noise seed
    (1, 6, 1), saved by fig10's read phase): the left hand is dark beside the box's face. Before the
    reader's hysteresis (65fc27c) noise split the hand's grey into "bars" and the left edge walked
    past the quiet zone and the box face into the hand: corners 157 px off, unreadable. (Now: the
    prior region's 61-px-window group still walks into the hand, its quadrilateral is implausible,
    and the whole-image search finds the 15-px-window group's, 1.04 px off.)"""
    data = Path(__file__).parent / "data"
    image = cv2.cvtColor(cv2.imread(str(data / "robot_seed1_manipulable_left.png")), cv2.COLOR_BGR2RGB)
    meta = json.loads((data / "robot_seed1_manipulable_left.json").read_text())
    truth = np.array(meta["true_corners_px"])
    reading = read_barcode(image, candidates("high"), prior=tuple(meta["prior_px"]))
    assert reading.found and reading.classified_as == "ROBOT", reading.reason
    assert np.max(np.linalg.norm(reading.corners_px - truth, axis=1)) < CORNER_TOLERANCE_PX
