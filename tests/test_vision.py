"""The cameras render the barcode that is classified; Table I from rendered images; stereo
localization of the box (Sec. VI-A, VI-C)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dexter_drake.app.cli import main
from dexter_drake.dexter.labelled_box import X_BQ, label_mesh
from dexter_drake.dexter.paths import MODELS_DIR
from dexter_drake.dexter.scenario import Scenario, ScenarioError
from dexter_drake.dexter.station import build_station
from dexter_drake.dexter.vision import barcode_scanline, capture_stereo, classify_label, localize_box
from dexter_drake.experiments.table1 import table1
from dexter_drake.perception.barcodes import pattern_by_name, texture_image


@pytest.fixture(scope="module")
def table():
    return table1()


def _view(**fields):
    station = build_station(Scenario(cameras=True, **fields))
    context = station.create_context()
    left, right = capture_stereo(station, context)
    return station, context, left, right


def test_measured_px_per_period_within_3_percent_of_pinhole(table):
    assert len(table["rows"]) == 9
    for row in table["rows"]:
        f_T_over_Z = 837.0 * row["period_mm"] / 1000.0 / row["depth_m"]
        assert row["px_per_period_pinhole"] == pytest.approx(f_T_over_Z)
        assert row["px_per_period_measured"] == pytest.approx(f_T_over_Z, rel=0.03), row


def test_table1_names_the_papers_inconsistent_75_cm_column(table):
    notes = " ".join(table["differences"])
    assert "2 mm at 75 cm" in notes and "6 mm at 75 cm" in notes
    assert "2 mm at 100 cm" not in notes
    mol = [m["mol"] for m in table["mol"]]
    assert mol[0] == pytest.approx(1.05) and mol[0] < mol[1] < mol[2]


def test_stereo_images_are_uint8_and_differ_between_cameras():
    _, _, left, right = _view()
    assert left.shape == right.shape == (480, 640, 3) and left.dtype == np.uint8
    assert np.mean(np.abs(left.astype(float) - right)) > 5


def test_low_pattern_on_the_table_is_classified():
    station, context, left, _ = _view(barcode="LOW-2")
    view = barcode_scanline(station, context)
    assert view.in_view and 0.8 < view.depth_m < 1.1
    result = classify_label(station, context, left)
    assert result.readable and result.classified_as == "LOW-2", result


def test_robot_on_the_table_is_below_nyquist():
    station, context, left, _ = _view()
    result = classify_label(station, context, left)
    assert not result.readable and result.reason == "below_nyquist"
    assert result.px_per_period < 2.0


def test_label_out_of_view_is_unreadable():
    station, context, left, _ = _view(barcode="LOW-1", head_q=[1.2, 0.82])
    assert not barcode_scanline(station, context).in_view
    result = classify_label(station, context, left)
    assert result.classified_as == "unreadable" and result.reason == "out_of_view"


def test_stereo_localization_of_the_box_within_1_cm():
    fix = localize_box(Scenario())
    assert fix.error_m < 0.01
    # The blob centroids alone triangulate to the visible surface, not the centre.
    assert np.linalg.norm(fix.p_WBo_surface - fix.p_WBo_true) > fix.error_m


def test_stereo_localization_of_a_yawed_box_off_centre():
    scenario = Scenario(seed=3, box_yaw=-0.33)
    scenario.box_position = [0.71, -0.09, scenario.box_position[2]]
    fix = localize_box(scenario)
    assert fix.error_m < 0.005
    assert fix.yaw_error_rad < np.radians(2.0)
    assert abs(fix.yaw_estimate - (-0.33)) < np.radians(2.0)
    assert np.allclose(fix.X_WB_estimate.translation(), fix.p_WBo_estimate)


def test_invalid_barcode_is_a_one_line_scenario_error():
    with pytest.raises(ScenarioError, match="'_'") as error:
        Scenario(barcode="BAD_TEXT").validate()
    assert len(str(error.value).splitlines()) == 1


def test_custom_label_is_generated_outside_the_repository():
    station = build_station(Scenario(barcode="HELLO 42"))
    assert station.label.text == "HELLO 42" and station.label.module_mm == 1.0
    assert MODELS_DIR not in label_mesh(station.label).parents


def test_committed_robot_quad_is_the_generated_one():
    import cv2

    committed = cv2.imread(str(MODELS_DIR / "barcodes" / "barcode_robot.png"), cv2.IMREAD_GRAYSCALE)
    assert np.array_equal(committed, texture_image(pattern_by_name("ROBOT")))


def test_label_sits_on_the_robot_facing_side(station):
    inspector = station.scene_graph.model_inspector()
    frame = station.plant.GetBodyFrameIdOrThrow(station.box.index())
    poses = [inspector.GetPoseInFrame(g) for g in inspector.GetGeometries(frame)
             if inspector.GetName(g).endswith("barcode")]
    assert len(poses) == 1
    assert poses[0].IsNearlyEqualTo(X_BQ, 1e-12)
    # Seen from the robot (+x_W ahead): the quad's normal points back at it, its +x to the robot's right.
    R = X_BQ.rotation().matrix()
    np.testing.assert_allclose(R[:, 2], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(R[:, 0], [0, -1, 0], atol=1e-12)


def test_table1_json_schema(capsys, monkeypatch, table):
    # The command's JSON of the module's Table I (computed once: ~14 s of rendering).
    monkeypatch.setattr("dexter_drake.experiments.table1.table1", lambda: table)
    assert main(["table1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert {r["depth_m"] for r in report["rows"]} == {1.0, 0.75, 0.5}
    assert {r["period_mm"] for r in report["rows"]} == {2.0, 6.0, 30.0}
    for row in report["rows"]:
        assert {"depth_m", "period_mm", "px_per_period_measured", "px_per_period_pinhole",
                "px_per_period_paper"} <= set(row)
    assert [m["mol_paper"] for m in report["mol"]] == [1.05, 2.32, 7.31]
    assert all({"depth_m", "mol", "mol_paper"} <= set(m) for m in report["mol"])


def test_fig2_writes_a_png(tmp_path, capsys):
    assert main(["fig2", "--out", str(tmp_path / "figs")]) == 0
    png = (tmp_path / "figs" / "fig2.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in (tmp_path / "figs").iterdir()] == ["fig2.png"]


def test_fig2_unwritable_out_is_one_line_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["fig2", "--out", str(blocker / "figs")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--out" in err
    assert [p.name for p in tmp_path.iterdir()] == ["file"]
