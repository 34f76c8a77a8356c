"""The command line: the main job runs, bad input is one line and exit code 2."""

from __future__ import annotations

import json

import pytest

from dexter_drake.app.cli import main


def test_hold_prints_json_report(capsys):
    assert main(["hold", "--duration", "0.5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["flange_drift_m"]["left"] < 1e-3
    assert report["manipulability"]["left"] > 0
    names = [m["name"] for m in report["models"]]
    assert any(n.endswith("left_arm") for n in names)


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ("time_step: [1\n", "malformed scenario"),
        ("box_yaw: 0.1\nfoo: 1\n", "unknown"),
        ("left_arm_q: [0, 0, 0, 5, 0, 0, 0]\n", "j4 = 5.0 rad is outside the joint limits"),
        ("box_yaw: .nan\n", "box_yaw"),
        ("robot_model: missing.sdf\n", "robot model file not found"),
    ],
)
def test_bad_scenario_is_one_line_and_exit_2(tmp_path, capsys, content, expected):
    path = tmp_path / "scenario.yaml"
    path.write_text(content)
    assert main(["hold", "--scenario", str(path), "--duration", "0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert expected in err


def test_malformed_model_file(tmp_path, capsys):
    model = tmp_path / "broken.sdf"
    model.write_text('<sdf version="1.9"><model name="x"><link name="a"><oops/></link></model></sdf>')
    path = tmp_path / "scenario.yaml"
    path.write_text(f"robot_model: {model}\n")
    assert main(["hold", "--scenario", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot load robot model" in err


def test_missing_scenario_file(capsys):
    assert main(["hold", "--scenario", "no/such/file.yaml"]) == 2
    assert "scenario file not found" in capsys.readouterr().err


FIG5_KEYS = {"seed", "held", "max_slip_m", "residual_N", "t", "mom_left", "mom_right", "mom_mean"}


@pytest.mark.slow
def test_fig5_json_schema_one_short_trial(capsys):
    assert main(["fig5", "--trials", "1", "--json", "--duration", "5", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "NaN" not in out
    report = json.loads(out)
    assert list(report) == ["trials"] and len(report["trials"]) == 1
    trial = report["trials"][0]
    assert FIG5_KEYS <= set(trial)
    assert trial["held"], trial["reason"]
    assert trial["max_slip_m"] < 0.005 and trial["residual_N"] < 1.5
    assert len(trial["t"]) == len(trial["mom_left"]) == len(trial["mom_right"]) == len(trial["mom_mean"])
    assert trial["t"][-1] >= 5.0 - 0.01


@pytest.mark.slow
def test_fig4_writes_png(tmp_path, capsys):
    assert main(["fig4", "--out", str(tmp_path), "--duration", "1"]) == 0
    png = tmp_path / "fig4.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["fig5", "--trials", "0"], "--trials must be positive"),
        (["fig5", "--duration", "-1"], "--duration must be positive"),
        (["fig5", "--jobs", "0"], "--jobs must be positive"),
        (["fig5", "--trials", "1", "--out", "{file}/sub"], "cannot create --out directory"),
        (["fig4", "--out", "{file}/sub"], "cannot create --out directory"),
    ],
)
def test_fig4_fig5_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, expected):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    argv = [a.replace("{file}", str(blocker)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert expected in err
