"""`dexter-drake sweep`: the plan, one row's verdict from a real inspection, bad input."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dexter_drake.app.cli import main
from dexter_drake.dexter.workspace import WORKSPACE, seeded_pose
from dexter_drake.experiments.sweep import SWEEP_KEYS, summarize, sweep_plan, trial_verdict
from dexter_drake.perception.barcodes import label_pattern, pattern_names


def test_the_plan_is_seeded_in_the_workspace_with_any_text():
    plan = sweep_plan(40, 3)
    assert plan == sweep_plan(40, 3) and plan != sweep_plan(40, 4)
    assert [p["seed"] for p in plan] == list(range(3000, 3040))
    assert all((p["x"], p["y"], p["yaw"]) == seeded_pose(p["seed"]) for p in plan)
    assert all(WORKSPACE.contains(p["x"], p["y"], p["yaw"]) for p in plan)
    paper = [p for p in plan if p["candidates"] is None]
    custom = [p for p in plan if p["candidates"] is not None]
    assert paper and custom and all(p["pattern"] in pattern_names() for p in paper)
    assert {len(p["pattern"]) for p in custom} <= set(range(1, 9))
    for p in custom:  # every label and its candidates fit the face
        label = label_pattern(p["pattern"], p["candidates"])
        assert label.module_mm >= 1.0 and p["pattern"] == p["candidates"][0]


def test_the_required_region_keeps_the_poses_out_of_reach():
    from dexter_drake.dexter.workspace import REQUIRED, grasp_height_at

    reachable, required = sweep_plan(50, 0), sweep_plan(50, 0, REQUIRED)
    assert [p["pattern"] for p in reachable] == [p["pattern"] for p in required]
    moved = [a["seed"] for a, b in zip(reachable, required, strict=True) if a["x"] != b["x"]]
    assert moved and len(moved) < 10  # only the seeds whose first draw is out of reach
    assert all(not WORKSPACE.contains(p["x"], p["y"], p["yaw"]) for p in required if p["seed"] in moved)
    assert any(not grasp_height_at(p["x"], p["y"], p["yaw"]).reachable for p in required)


# On the worker that runs the modules sharing `recorded_inspection` (a per-process cache,
# tests/conftest.py): elsewhere this test would simulate the whole inspection again.
@pytest.mark.xdist_group("recorded_inspection")
@pytest.mark.slow
def test_a_row_from_a_real_inspection_and_the_summary():
    from dexter_drake.phases.inspection import recorded_inspection

    report, _ = recorded_inspection("ROBOT", 0)
    plan = {"seed": 0, "x": report["box_position"][0], "y": report["box_position"][1],
            "yaw": report["box_yaw"], "pattern": "ROBOT", "candidates": None}
    row = trial_verdict(plan, report, 12.5)
    assert tuple(row) == SWEEP_KEYS
    assert row["held"] == report["grasp"]["held"] and row["stage_reached"] == "read"
    last = report["stages"][-1]
    assert row["read_correct"] == (last["correct"] and last["decoded"] == "ROBOT")
    assert (row["reason"] == "") == (row["read_correct"] and not report["failure"])
    failed = dict(row, held=False, read_correct=False, reason="slipped 62 mm during φ_cg")
    summary = summarize([row, failed])
    assert summary["trials"] == 2 and summary["held_rate"] == (row["held"] + 0) / 2
    assert {"reason": "slipped # mm during φ_cg", "trials": 1} in summary["failure_reasons"]
    json.dumps(summary, allow_nan=False)


@pytest.mark.parametrize(("args", "message"), [
    (["--trials", "0"], "--trials must be positive"),
    (["--trials", "2", "--seed", "-1"], "--seed must be a non-negative integer"),
    (["--trials", "2", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"], "not both"),
    (["--trials", "2", "--scheduler", "tcp://127.0.0.1:1"], "cannot reach the dask scheduler"),
    (["--trials", "2", "--region", "everywhere"], "--region"),
])
def test_sweep_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    assert main(["sweep", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists() or not list(out.iterdir())


# ---- interruptions: --resume, Ctrl-C, the --out lock --------------------------------------------
# Every test below replaces the trial (a whole inspection, minutes of CPU) with `fake_row`.

FAKE_TRIAL = '''
import os, time

def fake_row(plan):
    held = plan["seed"] % 3 != 0
    return {**{k: plan[k] for k in ("seed", "x", "y", "yaw", "pattern", "candidates")},
            "localization_error_m": 0.001 * (plan["seed"] % 7), "yaw_error_rad": 0.01,
            "held": held, "max_slip_m": 0.002, "stage_reached": "read" if held else "grasp",
            "read_correct": held, "decoded": plan["pattern"] if held else None,
            "reason": "" if held else "slipped 62 mm during phi_cg", "wall_s": 1.5}

def slow_after_two(plan):
    """The first two trials at once, every other one 60 s (a trial Ctrl-C must not wait for)."""
    if plan["seed"] % 1000 >= 2:
        time.sleep(60)
    return fake_row(plan)
'''


@pytest.fixture
def fake_trials(tmp_path, monkeypatch):
    """The module `fake_trials` (FAKE_TRIAL), importable here and by spawned workers."""
    import importlib
    import sys

    folder = tmp_path / "fake"
    folder.mkdir()
    (folder / "fake_trials.py").write_text(FAKE_TRIAL)
    monkeypatch.syspath_prepend(str(folder))
    sys.modules.pop("fake_trials", None)
    return importlib.import_module("fake_trials")


def _sweep(out, *extra, trials=7, seed=4):
    return main(["sweep", "--trials", str(trials), "--seed", str(seed), "--jobs", "1", "--out",
                 str(out), *extra])


def _stop_after(count, fake):
    """A trial function that raises KeyboardInterrupt (as Ctrl-C would) at its `count`-th call."""
    calls = []

    def trial(plan):
        calls.append(plan["seed"])
        if len(calls) > count:
            raise KeyboardInterrupt
        return fake.fake_row(plan)
    return trial, calls


def test_a_resumed_sweep_gives_the_uninterrupted_report_byte_for_byte(tmp_path, capsys, monkeypatch,
                                                                      fake_trials):
    import dexter_drake.experiments.sweep as sweep

    monkeypatch.setattr(sweep, "_trial_job", fake_trials.fake_row)
    whole = tmp_path / "whole"
    assert _sweep(whole) == 0
    whole_out = capsys.readouterr().out

    stopped = tmp_path / "stopped"
    trial, _ = _stop_after(3, fake_trials)
    monkeypatch.setattr(sweep, "_trial_job", trial)
    assert _sweep(stopped) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "3 of 7 trials finished" in err[0] and "--resume" in err[0]
    partial = stopped / "sweep.partial.jsonl"
    lines = partial.read_text().splitlines()
    assert len(lines) == 4 and json.loads(lines[0])["sweep"]["seed"] == 4
    assert not (stopped / "sweep.json").exists()
    with open(partial, "a") as f:  # a kill in the middle of writing a row leaves part of it
        f.write('{"seed": 4003, "x": 0.6')

    assert _sweep(stopped) == 2  # without --resume: refused, the partial file kept
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "add --resume" in err[0] and partial.exists()

    trial, calls = _stop_after(2, fake_trials)
    monkeypatch.setattr(sweep, "_trial_job", trial)
    assert _sweep(stopped, "--resume") == 130  # interrupted again, after two more
    assert calls == [4003, 4004, 4005] and "5 of 7 trials finished" in capsys.readouterr().err

    trial, calls = _stop_after(99, fake_trials)
    monkeypatch.setattr(sweep, "_trial_job", trial)
    assert _sweep(stopped, "--resume") == 0
    assert calls == [4005, 4006]
    resumed_out = capsys.readouterr().out
    assert resumed_out.replace(str(stopped), "OUT") == whole_out.replace(str(whole), "OUT")
    for name in ("sweep.json", "failure_reasons.md", "sweep_map.png"):
        assert (stopped / name).read_bytes() == (whole / name).read_bytes(), name
    assert not partial.exists() and not (stopped / ".dexter-drake.lock").exists()

    assert _sweep(stopped, "--resume") == 2  # nothing left to resume
    assert "nothing to resume" in capsys.readouterr().err

    trial, _ = _stop_after(0, fake_trials)  # stopped before any trial finished: no file to resume
    monkeypatch.setattr(sweep, "_trial_job", trial)
    assert _sweep(tmp_path / "early") == 130
    assert "0 of 7 trials finished, nothing kept" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "early").iterdir()) == []


@pytest.mark.parametrize(("header", "message"), [
    ({"seed": 5, "trials": 7, "region": "reachable"}, "another sweep (seed 5, 7 trials"),
    ({"seed": 4, "trials": 8, "region": "reachable"}, "another sweep (seed 4, 8 trials"),
    ({"seed": 4, "trials": 7, "region": "required"}, "region required"),
    ({"seed": 4, "trials": 7, "region": "reachable", "code": "0" * 64}, "other code"),
    (None, "other code"),
])
def test_a_partial_file_of_another_sweep_is_never_resumed_or_deleted(tmp_path, capsys, monkeypatch,
                                                                     fake_trials, header, message):
    import dexter_drake.experiments.sweep as sweep
    from dexter_drake.cache import code_fingerprint

    calls = []
    monkeypatch.setattr(sweep, "_trial_job", lambda plan: calls.append(plan) or fake_trials.fake_row(plan))
    out = tmp_path / "out"
    out.mkdir()
    partial = out / "sweep.partial.jsonl"
    first = json.dumps({"sweep": {"code": code_fingerprint(), **header}} if header else {"seed": 4000})
    partial.write_text(first + "\n")
    before = partial.read_bytes()
    assert _sweep(out, "--resume") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot resume" in err[0] and message in err[0]
    assert _sweep(out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ("another sweep" in err[0] or "add --resume" in err[0])
    assert partial.read_bytes() == before and not calls and not (out / "sweep.json").exists()


def test_resume_needs_out(capsys):
    assert main(["sweep", "--trials", "2", "--resume"]) == 2
    assert "--resume needs --out" in capsys.readouterr().err


def test_an_out_another_run_is_writing_is_refused_and_a_stale_lock_taken_over(tmp_path, capsys,
                                                                              monkeypatch, fake_trials):
    import subprocess
    import sys

    import dexter_drake.experiments.sweep as sweep
    from dexter_drake.app.commands.common import out_lock

    calls = []
    monkeypatch.setattr(sweep, "_trial_job", lambda plan: calls.append(plan) or fake_trials.fake_row(plan))
    out = tmp_path / "out"
    out.mkdir()
    with out_lock(out, "sweep"):  # a live writer (this process, through another open file)
        for argv in (["sweep", "--trials", "2", "--jobs", "1"], ["inspect", "--no-playback"],
                     ["sweep", "--trials", "2", "--jobs", "1", "--resume"]):
            assert main([*argv, "--out", str(out)]) == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and "being written by another run" in err[0], err
            assert f"pid {__import__('os').getpid()}" in err[0]
    assert not calls and sorted(p.name for p in out.iterdir()) == []

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True)
    (out / ".dexter-drake.lock").write_text(f"{dead.stdout.strip()} sweep\n")  # left by a killed run
    assert _sweep(out, trials=2) == 0 and len(calls) == 2
    assert (out / "sweep.json").exists() and not (out / ".dexter-drake.lock").exists()


@pytest.mark.skipif(__import__("os").name != "posix", reason="process groups and SIGINT")
def test_ctrl_c_stops_the_pool_at_once_keeps_the_finished_trials_and_says_how_to_resume(tmp_path,
                                                                                       fake_trials):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "out"
    script = ("import sys, fake_trials, dexter_drake.experiments.sweep as s\n"
              "from dexter_drake.app.cli import main\n"
              "s._trial_job = fake_trials.slow_after_two\n"
              "sys.exit(main(['sweep', '--trials', '6', '--seed', '3', '--jobs', '2', '--out', "
              f"{str(out)!r}]))\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(tmp_path / "fake"), *sys.path])}
    process = subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    partial = out / "sweep.partial.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (partial.exists()
                                                and len(partial.read_text().splitlines()) == 3):
        time.sleep(0.1)
    assert len(partial.read_text().splitlines()) == 3, "the two fast trials did not finish"
    time.sleep(0.5)  # the two slow trials are running, four are pending
    os.killpg(process.pid, signal.SIGINT)  # as the terminal's Ctrl-C: the whole process group
    start = time.monotonic()
    _, err = process.communicate(timeout=30)
    elapsed = time.monotonic() - start
    assert process.returncode == 130, err
    assert elapsed < 2.0, elapsed
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "2 of 6 trials finished" in lines[0] and "--resume" in lines[0], err
    assert len(partial.read_text().splitlines()) == 3
    assert not (out / ".dexter-drake.lock").exists()
    left = None
    for _ in range(30):  # no worker is left running (the last ones may take a moment to be reaped)
        left = subprocess.run(["ps", "-o", "pid=,args=", "-g", str(process.pid)], capture_output=True,
                              text=True).stdout.strip()
        if not left:
            break
        time.sleep(0.1)
    assert not left, left


def test_inspect_removes_the_staging_folders_of_a_killed_run_before_its_own(tmp_path, capsys,
                                                                           monkeypatch):
    import dexter_drake.app.commands.inspect as inspect
    import dexter_drake.app.report as report

    out = tmp_path / "out"
    (out / ".inspect-killed1").mkdir(parents=True)
    (out / ".inspect-killed1" / "report.json").write_text("{}")
    (out / ".inspect-killed2").mkdir()
    (out / "mine.txt").write_text("kept")
    seen = []

    def fake_run(pattern, candidates, seed, folder, **kwargs):
        seen.append(sorted(p.name for p in folder.iterdir()))
        assert (folder / ".dexter-drake.lock").exists()
        return {}
    monkeypatch.setattr(inspect, "run_inspect", fake_run)
    monkeypatch.setattr(report, "print_summary", lambda data: None)
    assert main(["inspect", "--no-playback", "--out", str(out)]) == 0
    assert seen == [[".dexter-drake.lock", "mine.txt"]]
    assert "staging folder of an interrupted run" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]


def test_inspect_leaves_one_runs_artefacts_in_out(tmp_path):
    from dexter_drake.app.commands.inspect import move_into_place

    out, staging = tmp_path / "out", tmp_path / "out" / ".inspect-x"
    staging.mkdir(parents=True)
    for name in ("report.json", "playback.html", "left_camera_table.png", "left_camera_acute.png",
                 "notes.txt"):
        (out / name).write_text("earlier")
    for name in ("report.json", "left_camera_table.png", "conditioning.png"):
        (staging / name).write_text("this run")
    move_into_place(staging, out)
    assert {p.name: p.read_text() for p in out.iterdir() if p.is_file()} == {
        "report.json": "this run", "left_camera_table.png": "this run",
        "conditioning.png": "this run", "notes.txt": "earlier"}


# ---- a damaged partial file: every field of every row checked ------------------------------------

BAD_VALUES = {  # field → values a damaged or hand-edited partial file may hold instead
    "seed": ["4000", 4000.0, True, -1, None, 10**6],
    "x": ["0.6", math.nan, math.inf, None, True, [0.6]],
    "yaw": [-math.inf, "0", False],
    "held": ["yes", 1, None, 0.0],
    "read_correct": ["no", 0, [True]],
    "pattern": [5, None, ["ROBOT"]],
    "stage_reached": [0, None],
    "reason": [None, 1, {"why": "x"}],
    "decoded": [5, ["A"], True],
    "candidates": ["GRUPEN", [1, 2], {"a": 1}, 3],
    "localization_error_m": [-0.1, "0.001", math.nan, True],
    "yaw_error_rad": [math.inf, [0.01]],
    "max_slip_m": [-1e-9, "big"],
    "wall_s": [None, -1.0, math.nan, "1.5"],
    "(missing)": [None],
    "(unknown)": [None],
}


def _damaged(row: dict, field: str, value) -> dict:
    row = dict(row)
    if field == "(missing)":
        del row["reason"]
    elif field == "(unknown)":
        row["colour"] = "red"
    else:
        row[field] = value
    return row


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_damaged_row_anywhere_is_refused_naming_its_line(data, tmp_path_factory, monkeypatch):
    """A partial file of this sweep whose row `k` has one field replaced by a value of another type,
    out of range or not finite (NaN and Infinity as Python's json writes them), missing or unknown:
    `--resume` refuses in one line naming the line and the field, runs no trial, and leaves the
    file as it was and nothing else in --out."""
    import dexter_drake.experiments.sweep as sweep
    from dexter_drake.cache import code_fingerprint

    monkeypatch.setattr(sweep, "_trial_job", lambda plan: pytest.fail("a trial ran"))
    trials, seed = 5, 4
    plan = sweep_plan(trials, seed)
    rows = [{**p, "localization_error_m": 0.001, "yaw_error_rad": 0.01, "held": True, "max_slip_m": 0.002,
             "stage_reached": "read", "read_correct": True, "decoded": p["pattern"], "reason": "",
             "wall_s": 1.5} for p in plan[:4]]
    k = data.draw(st.integers(0, len(rows) - 1))
    field = data.draw(st.sampled_from(sorted(BAD_VALUES)))
    value = data.draw(st.sampled_from(BAD_VALUES[field]))
    rows[k] = _damaged(rows[k], field, value)
    out = tmp_path_factory.mktemp("out")
    partial = out / "sweep.partial.jsonl"
    header = {"sweep": {"seed": seed, "trials": trials, "region": "reachable", "code": code_fingerprint()}}
    partial.write_text("".join(json.dumps(item) + "\n" for item in [header, *rows]))
    before = partial.read_bytes()
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["sweep", "--trials", str(trials), "--seed", str(seed), "--jobs", "1", "--out", str(out),
                     "--resume"])
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    assert f"line {k + 2} " in lines[0], lines[0]
    named = {"(missing)": "reason", "(unknown)": "colour"}.get(field, field)
    assert named in lines[0] or (field == "seed" and "trial" in lines[0]), lines[0]
    assert partial.read_bytes() == before and [p.name for p in out.iterdir()] == [partial.name]


def test_every_row_a_sweep_writes_passes_the_check():
    from dexter_drake.experiments.sweep import check_row

    docs = Path(__file__).resolve().parent.parent / "docs"
    for path in (docs / "sweep.json", docs / "sweep_seed1" / "sweep.json"):
        for row in json.loads(path.read_text())["trials"]:
            assert check_row(row) is row
