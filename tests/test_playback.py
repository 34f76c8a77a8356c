"""Meshcat playback: the recorded StaticHtml opens offline in headless Chromium and shows Dexter."""

from __future__ import annotations

import os
import shutil
import subprocess

import cv2
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from dexter_drake.app.playback import Recorder, start_meshcat
from dexter_drake.control.law.language import R2
from dexter_drake.dexter.control import STANDARD_PRIMITIVES
from dexter_drake.dexter.controlled_station import build_controlled_station

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html, png, tmp_path):
    subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         f"--user-data-dir={tmp_path / 'chromium-profile'}", "--window-size=800,600",
         "--virtual-time-budget=8000", f"--screenshot={png}", f"file://{html}"],
        check=True, capture_output=True, timeout=120)


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"), reason="chromium not installed")
def test_playback_html_shows_the_robot(tmp_path):
    meshcat = start_meshcat()
    controlled = build_controlled_station({"R2": R2}, STANDARD_PRIMITIVES, meshcat=meshcat)
    context = controlled.create_context()
    recorder = Recorder(meshcat, controlled.station.visualizer)
    recorder.start()
    Simulator(controlled.diagram, context).AdvanceTo(0.5)
    html = recorder.save(tmp_path / "playback.html")
    assert html.stat().st_size > 1e6  # self-contained: the three.js viewer and the meshes inline
    assert "http://" not in html.read_text()[:2000]

    png = tmp_path / "shot.png"
    screenshot(html, png, tmp_path)
    image = cv2.imread(str(png))
    assert image is not None and image.shape[:2] == (600, 800)
    # Not blank: Meshcat's background is a smooth grey gradient; the robot and the table add
    # dark and saturated pixels (the grey column, the black hands, the brown table).
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    saturated = np.count_nonzero(hsv[..., 1] > 80)
    dark = np.count_nonzero(hsv[..., 2] < 90)
    assert saturated > 2000 and dark > 500, (saturated, dark)
