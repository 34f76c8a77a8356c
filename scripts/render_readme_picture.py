"""Render the README's picture: an overview of Dexter at the table and its left camera's view.

    PYTHONPATH=. python scripts/render_readme_picture.py [--out docs/dexter.png]

The overview camera (for this picture only, not part of the station) stands in front of the robot
and to its right, looking at the robot; it is rendered through the station's `query_object` port
(`QueryObject.RenderColorImage`) with the station's VTK renderer and lights. The right half is
the left head camera's image of the default scene (box on the table with the "ROBOT" label, ≈ 1 m
away) as rendered, before the NTSC camera model (whose sensor noise would not compress into the
README's size budget).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import cv2
import numpy as np
from pydrake.geometry import ClippingRange, ColorRenderCamera, RenderCameraCore
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraInfo

from dexter_drake.dexter.cameras import RENDERER
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import build_station
from dexter_drake.dexter.vision import render

EYE_W = np.array([2.1, -1.3, 1.8])  # in front of the robot (+x) and to its right (-y)
TARGET_W = np.array([0.45, 0.0, 1.05])


def look_at(eye: np.ndarray, target: np.ndarray) -> RigidTransform:
    """X_WC of a Drake camera (+z forward, +x right, +y down) at `eye` looking at `target`."""
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), eye)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/dexter.png")
    args = parser.parse_args()

    station = build_station(Scenario(cameras=True))
    context = station.create_context()
    query = station.diagram.GetOutputPort("query_object").Eval(context)
    info = CameraInfo(width=640, height=480, fov_y=np.radians(45.0))
    camera = ColorRenderCamera(RenderCameraCore(RENDERER, info, ClippingRange(0.05, 20.0),
                                                RigidTransform()), False)
    overview = query.RenderColorImage(camera, station.scene_graph.world_frame_id(),
                                      look_at(EYE_W, TARGET_W))
    left = render(station, context, "left_camera")
    picture = np.hstack([np.array(overview.data[..., :3]), np.full((480, 8, 3), 255, np.uint8), left])
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    temporary = out.with_name(f".{out.name}.tmp.png")
    cv2.imwrite(str(temporary), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    os.replace(temporary, out)
    print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KB)")


if __name__ == "__main__":
    main()
