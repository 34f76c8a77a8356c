"""`dexter-drake inspect`: the whole task in simulation, its report and its artefacts."""

from __future__ import annotations

import json

import pytest

from dexter_drake.app.cli import main


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("inspect")
    assert main(["inspect", "--out", str(out)]) == 0
    return out, json.loads((out / "report.json").read_text())


@pytest.mark.slow
def test_robot_is_grasped_classified_and_decoded_at_the_acute_stage(run):
    _, report = run
    assert report["pattern"] == "ROBOT" and report["seed"] == 0
    assert report["grasp"]["held"] and report["grasp"]["max_slip_m"] < 0.005
    assert report["localization_error_m"] < 0.01
    stages = {s["name"]: s for s in report["stages"]}
    assert list(stages) == ["table", "manipulable", "acute"]
    assert stages["table"]["classified_as"] == "unreadable"  # below 2 px per period at ~1 m
    assert stages["acute"]["classified_as"] == "ROBOT" and stages["acute"]["correct"]
    assert stages["acute"]["decoded"] == "ROBOT"
    distances = [stages[n]["distance_m"] for n in ("table", "manipulable", "acute")]
    assert distances == sorted(distances, reverse=True)  # the box comes closer at every stage
    mol = [stages[n]["mol"] for n in ("table", "manipulable", "acute")]
    assert mol == sorted(mol)  # ... and its localizability rises
    assert report["wall_s"] > 0
    parts = report["timing_s"]
    assert {"setup", "localization", "simulation", "reads", "series"} <= set(parts)
    assert 0 < sum(parts.values()) <= report["wall_s"]


@pytest.mark.slow
def test_artefacts_are_written_and_nothing_half_written_is_left(run):
    out, _ = run
    names = sorted(p.name for p in out.iterdir())
    assert names == ["conditioning.png", "left_camera_acute.png", "left_camera_manipulable.png",
                     "left_camera_table.png", "playback.html", "report.json"]
    assert (out / "playback.html").stat().st_size > 1e6


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--pattern", "ROB_OT"], "'_'"),
        (["--pattern", "ROBOT", "--candidates", "A,B_"], "'_'"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    assert main(["inspect", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists() or not list(out.iterdir())


def test_unwritable_out_is_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["inspect", "--out", str(blocker / "sub")]) == 2
    assert "--out" in capsys.readouterr().err


@pytest.mark.slow
def test_same_seed_same_report(run, tmp_path):
    _, first = run
    assert main(["inspect", "--no-playback", "--out", str(tmp_path)]) == 0
    second = json.loads((tmp_path / "report.json").read_text())
    for report in (first, second):
        report.pop("wall_s")
        report.pop("timing_s")
    assert first == second


def test_custom_candidates_share_the_label_module():
    from dexter_drake.perception.barcodes import candidate_pool

    pool = candidate_pool("DRAKE", ["ROBOT", "WAM"])
    assert [p.name for p in pool] == ["ROBOT", "WAM", "DRAKE"]
    assert len({(p.module_mm, p.size_mm) for p in pool}) == 1


@pytest.mark.slow
def test_a_low_frequency_pattern_is_read_on_the_table_and_the_robot_goes_no_further(tmp_path):
    """The decision of Sec. VI-C: a 30 mm-period pattern needs no grasp at all."""
    assert main(["inspect", "--pattern", "LOW-2", "--no-playback", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert [s["name"] for s in report["stages"]] == ["table"]
    assert report["stages"][0]["classified_as"] == "LOW-2" and report["stages"][0]["reliable"]
    assert report["grasp"]["attempted"] is False


@pytest.mark.slow
def test_report_has_the_fusion_block_of_eyes_and_hands(run):
    """Sec. VII's future work: each stage's error of eyes, hands and their fusion, and the width."""
    _, report = run
    fusion = report["fusion"]
    assert fusion["started"]
    stages = {s["name"]: s for s in fusion["stages"]}
    assert list(stages) == ["table", "manipulable", "acute"]
    keys = {"name", "error_visual_m", "error_kinematic_m", "error_fused_m", "sigma_fused_m"}
    assert all(keys <= set(s) for s in stages.values())
    assert stages["table"]["error_kinematic_m"] is None  # nothing in the hands yet
    for name in ("manipulable", "acute"):
        s = stages[name]
        assert 0 < s["error_kinematic_m"] < 0.01 and 0 < s["error_fused_m"] < 0.005
        assert 0 < s["sigma_fused_m"] < s["sigma_kinematic_m"]
    size = fusion["size"]
    assert size["true_m"] == pytest.approx(0.20)
    assert abs(size["estimate_m"] - size["true_m"]) < 0.02 and size["sigma_m"] > 0
    # Every sample carries the plant's M only as "true", for scoring.
    assert all("true" in s for s in fusion["samples"])
    # The eyes' calibrated mean corner error (≈ −0.15 px in u and v, dexter.calibration) is
    # subtracted: what is left at the held fixes is centred on zero, not on that shift.
    assert fusion["model"]["detector_calibration"]["poses_used"] >= 10
    errors = [e for s in fusion["samples"] if "pixel_error_px" in s and s["phase"] != "table"
              for e in s["pixel_error_px"]["left_camera"] + s["pixel_error_px"]["right_camera"]]
    assert len(errors) == 24 and abs(sum(errors) / len(errors)) < 0.05  # 3 held fixes × 2 views × 4
    # inspect's eyes fix M on the table, when the grasp closes and at each later read only.
    fixes = [s["phase"] for s in fusion["samples"] if "visual" in s]
    assert fixes == ["table", "grasp", "manipulable", "acute"]
    assert fusion["model"]["visual_period_s"] is None


@pytest.mark.slow
def test_fused_error_is_no_worse_than_the_better_sensor_at_every_stage(run):
    """The closed loop: at the end of φ_cg and of φ_R3 ◁ φ_wc, the fused estimate of M is at least
    as good as the better of eyes and hands alone — within the fused estimate's own 1σ, since the
    eyes' calibrated bias is shared by every fix and no filter can average it away. Where the
    eyes miss the final read, the fused estimate must beat the hands alone outright."""
    _, report = run
    for s in report["fusion"]["stages"]:
        if s["name"] == "table":
            continue
        alone = [e for e in (s["error_visual_m"], s["error_kinematic_m"]) if e is not None]
        assert s["error_fused_m"] <= min(alone) + s["sigma_fused_m"], s
        if s["error_visual_m"] is None:
            assert s["error_fused_m"] < s["error_kinematic_m"]


@pytest.mark.slow
def test_fusion_command_prints_the_table_and_writes_figure_and_json(run, tmp_path, capsys, monkeypatch):
    """`dexter-drake fusion` on the inspect run's own fusion block (the batch itself is what
    `experiments.fusion.fusion` does with N such runs; its summary is computed here for real)."""
    import dexter_drake.experiments.fusion as fusion_module
    from dexter_drake.experiments.fusion import summarize

    _, report = run
    trial = {"seed": 0, "failure": report["failure"], **report["fusion"]}

    def one_trial(trials, seed, jobs, scheduler, progress, checkpoint=None):
        return {"pattern": "ROBOT", "seed": seed, "trials": [trial], "summary": summarize([trial])}, {}
    monkeypatch.setattr(fusion_module, "fusion", one_trial)
    assert main(["fusion", "--trials", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "manipulable" in out and "NEES" in out and "width along the squeeze axis" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fusion.json", "fusion.png"]
    data = json.loads((tmp_path / "fusion.json").read_text())
    summary = data["summary"]
    assert set(summary["median_error_m"]) == {"visual", "kinematic", "fused"}
    lo, hi = summary["nees_bounds_95"]
    assert 0 < lo < 3 < hi
    assert {"median", "p95"} <= set(summary["size_error_m"])


@pytest.mark.parametrize("args", [["--trials", "0"], ["--jobs", "0"]])
def test_fusion_bad_counts_are_exit_2(args, capsys):
    assert main(["fusion", *args]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
