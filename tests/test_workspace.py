"""The stated workspace, the seeded placements drawn from it, and `inspect --scenario`."""

from __future__ import annotations

import pytest

from dexter_drake.app.cli import main
from dexter_drake.dexter.scenario import ScenarioError, load_scenario_and_fields
from dexter_drake.dexter.workspace import WORKSPACE, seeded_pose
from dexter_drake.phases.grasp import fig5_poses
from dexter_drake.phases.inspection import inspection_scenario


def test_the_workspace_covers_the_required_region():
    assert WORKSPACE.x[0] <= 0.58 and WORKSPACE.x[1] >= 0.72
    assert WORKSPACE.y[0] <= -0.10 and WORKSPACE.y[1] >= 0.10
    assert WORKSPACE.yaw[0] <= -0.35 and WORKSPACE.yaw[1] >= 0.35


def test_seeded_placements_come_from_the_workspace_and_repeat():
    poses = [seeded_pose(s) for s in range(40)]
    assert all(WORKSPACE.contains(*p) for p in poses)
    assert poses == [seeded_pose(s) for s in range(40)]
    assert min(p[2] for p in poses) < -0.2 and max(p[2] for p in poses) > 0.2  # yaw is drawn
    assert all(WORKSPACE.contains(x, y, yaw) for _, x, y, yaw in fig5_poses(20, 7))


def test_a_scenario_file_fixes_what_it_sets_and_the_seed_draws_the_rest(tmp_path):
    path = tmp_path / "box.yaml"
    path.write_text("box_position: [0.66, 0.05, 0.80]\nbarcode: DRAKE\n")
    base, fixed = load_scenario_and_fields(path)
    assert fixed == {"box_position", "barcode"}
    scenario = inspection_scenario("DRAKE", 5, base, fixed, workspace=True)
    assert scenario.box_position == [0.66, 0.05, 0.80]
    assert scenario.box_yaw == seeded_pose(5)[2] and scenario.cameras
    free = inspection_scenario("DRAKE", 5, workspace=True)
    assert free.box_position[:2] == list(seeded_pose(5)[:2])
    near_centre = inspection_scenario("DRAKE", 5)  # the demonstration's default placement
    assert near_centre.box_yaw == 0.0 and 0.62 <= near_centre.box_position[0] <= 0.68
    with pytest.raises(ScenarioError, match="non-negative"):
        inspection_scenario("DRAKE", -1)


@pytest.mark.parametrize(("args", "message"), [
    (["--seed", "-1"], "--seed must be a non-negative integer"),
    (["--pattern", "ABCDEFGHI"], "at most 8 fit"),
    (["--scenario", "missing.yaml"], "scenario file not found"),
])
def test_inspect_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    assert main(["inspect", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists()
