"""Meshcat playback: record a simulation with Drake's own Meshcat and save it as one HTML file.

`Recorder` starts a headless Meshcat server on localhost (no network needed), records every
published frame of the station's `MeshcatVisualizer`, and writes `meshcat.StaticHtml()` — a
self-contained page (~2–3 MB) that replays the run offline in any browser.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from pydrake.geometry import Meshcat, MeshcatParams


def start_meshcat() -> Meshcat:
    """A Meshcat server on a free localhost port (Drake's viewer, not the meshcat-python package),
    only to record the run into a file: Drake's line announcing its address is not printed (no one
    is meant to open it, and it closes when the command ends)."""
    import logging

    params = MeshcatParams()
    params.host = "localhost"
    params.port = 0  # any free port; several processes may record at once
    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(max(logging.WARNING, level))
    try:
        return Meshcat(params)
    finally:
        log.setLevel(level)


class Recorder:
    """Records a station's visualizer between `start()` and `save(path)`."""

    def __init__(self, meshcat: Meshcat, visualizer):
        self.meshcat = meshcat
        self.visualizer = visualizer

    def start(self) -> None:
        self.visualizer.StartRecording(set_transforms_while_recording=False)

    def save(self, path: str | Path) -> Path:
        """Stop, publish the animation and write the static HTML atomically to `path`."""
        self.visualizer.StopRecording()
        self.visualizer.PublishRecording()
        html = self.meshcat.StaticHtml()
        path = Path(path)
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        tmp = Path(temporary)
        try:
            with os.fdopen(handle, "w", encoding="utf-8") as f:
                f.write(html)
            tmp.chmod(0o644)
            tmp.replace(path)
        finally:
            if tmp.exists():  # a failed write (a full disk) leaves nothing behind
                tmp.unlink()
        return path
