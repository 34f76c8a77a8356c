"""`dexter-drake sweep`: the plan, one row's verdict from a real inspection, bad input."""

from __future__ import annotations

import json

import pytest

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
