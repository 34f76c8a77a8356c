"""The example scripts run as a user would run them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.mark.parametrize(
    ("script", "args", "expected"),
    [
        ("example_station.py", [], "head tilt after 1 s"),
        ("example_compose_law.py", [], "mm from the target"),
        ("example_playback.py", ["--duration", "0.3"], "wrote"),
    ],
)
def test_example_runs(script, args, expected, tmp_path):
    if script == "example_playback.py":
        args = [*args, "--out", str(tmp_path / "playback.html")]
    result = subprocess.run([sys.executable, str(SCRIPTS / script), *args], capture_output=True,
                            text=True, timeout=300, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert expected in result.stdout
