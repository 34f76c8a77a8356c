"""The example scripts run as a user would run them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from dexter_drake.robots.loading import example_robot_data_dir

EXAMPLES = Path(__file__).resolve().parents[1] / "scripts" / "examples"


@pytest.mark.parametrize(
    ("script", "args", "expected"),
    [
        ("station.py", [], "head tilt after 1 s"),
        ("compose_law.py", [], "mm from the target"),
        ("playback.py", ["--duration", "0.3"], "wrote"),
        ("any_robot.py", ["--duration", "3"], "mm from the target"),
    ],
)
def test_example_runs(script, args, expected, tmp_path):
    if script == "any_robot.py" and example_robot_data_dir() is None:
        pytest.skip("example-robot-data not installed (pip install -e '.[robots]')")
    if script in ("playback.py", "any_robot.py"):
        args = [*args, "--out", str(tmp_path / "playback.html")]
    result = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True,
                            text=True, timeout=300, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert expected in result.stdout
    if script == "any_robot.py":  # the hand reached its target within a millimetre
        assert float(result.stdout.split(" mm from the target")[0].split()[-1]) < 1.0
