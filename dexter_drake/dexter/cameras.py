"""Dexter's stereo cameras as Drake `RgbdSensor`s (Sec. VI: 640×480 images, focal length 837 px).

Intrinsics are the paper's (its "837 mm" focal length read as 837 pixels, the value that reproduces
Table I): f = 837 px, principal point (319.5, 239.5). The sensors hang on the head's ``left_camera``
/ ``right_camera`` frames (Drake's camera convention: +z forward, +x right, +y down; baseline 0.24
m, models/sdf/head.sdf) and render with RenderEngineVtk.

Why `RgbdSensor` and not `CameraConfig`/`ApplyCameraConfig`: ApplyCameraConfig builds a *sampled*
sensor (`RgbdSensorDiscrete`, a zero-order hold at `fps`) and an LCM image publisher. Its image at
t = 0 is the hold's empty initial value, and the experiments here evaluate a view on demand in the
context they are inspecting (a posture, not a time). A plain `RgbdSensor` renders when its port is
evaluated and caches the image until the scene moves, which is exactly that. The intrinsics and
the renderer are the same ones a CameraConfig would hold.

Lighting: RenderEngineVtk's default is one camera-frame headlight. We keep a dimmed headlight and
add a world-frame directional light from above and in front of the robot, so that the label on the
box's vertical robot-facing side is lit evenly and its white stays below saturation (a white of
≈ 200 DN, bars ≈ 0 DN) while the table top and box top read as different surfaces.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    LightParameter,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

RENDERER = "vtk"
WIDTH_PX, HEIGHT_PX = 640, 480
FOCAL_PX = 837.0
CENTER_PX = (319.5, 239.5)
CAMERA_NAMES = ("left_camera", "right_camera")
CLEAR_COLOR = (0.55, 0.6, 0.65)  # the lab beyond the table: a mid grey-blue


# The sensors render SUPERSAMPLE × SUPERSAMPLE subpixels per image pixel and `area_average` folds
# them back: each pixel then integrates the light over its area, as a CCD does. VTK point-samples
# its pixels and does not mipmap textures, so a barcode texture seen at 2–4 pixels per period
# aliases into moiré at the native resolution — an artefact of the renderer, not of the camera.
SUPERSAMPLE = 3


def camera_info(supersample: int = 1) -> CameraInfo:
    """The paper's camera: 640×480, f = 837 px, centre (319.5, 239.5); `supersample` > 1 gives the
    same camera on a finer pixel grid (pixel u's area [u − ½, u + ½] holds s subpixels)."""
    s = supersample
    return CameraInfo(width=WIDTH_PX * s, height=HEIGHT_PX * s, focal_x=FOCAL_PX * s,
                      focal_y=FOCAL_PX * s, center_x=s * (CENTER_PX[0] + 0.5) - 0.5,
                      center_y=s * (CENTER_PX[1] + 0.5) - 0.5)


def area_average(image: np.ndarray, supersample: int = SUPERSAMPLE) -> np.ndarray:
    """Fold an (s·H) × (s·W) × C render into H × W × C by averaging each s × s block (uint8)."""
    s = supersample
    if s == 1:
        return image
    h, w = image.shape[0] // s, image.shape[1] // s
    # Integer block sums (exact in any order, so equal to a float32 mean's sum), column offsets
    # first, then row offsets: strided slices instead of numpy's slow reduction over two axes.
    columns = image[: h * s, : w * s].astype(np.uint16).reshape(h * s, w, s, -1)
    rows = sum(columns[:, :, k] for k in range(1, s)) + columns[:, :, 0]
    blocks = rows.reshape(h, s, w, -1)
    total = sum(blocks[:, k] for k in range(1, s)) + blocks[:, 0]
    return np.rint(total.astype(np.float32) / np.float32(s * s)).astype(np.uint8)


def intrinsics() -> np.ndarray:
    """K (3 × 3, px) of `camera_info` (equals perception.stereo.DEXTER_K)."""
    return camera_info().intrinsic_matrix()


def render_engine_params() -> RenderEngineVtkParams:
    """VTK parameters: a dimmed headlight plus a light from above-front (module docstring)."""
    headlight = LightParameter(type="directional", frame="camera", intensity=0.55,
                               direction=[0.0, 0.0, 1.0])
    overhead = LightParameter(type="directional", frame="world", intensity=0.6,
                              direction=[0.6, 0.0, -0.8])
    return RenderEngineVtkParams(lights=[headlight, overhead],
                                 default_clear_color=list(CLEAR_COLOR))


def add_renderer(scene_graph: SceneGraph) -> None:
    """Add the VTK renderer named `RENDERER` to `scene_graph` (once)."""
    if not scene_graph.HasRenderer(RENDERER):
        scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(render_engine_params()))


def add_camera(
    builder: DiagramBuilder,
    scene_graph: SceneGraph,
    parent_frame_id,
    X_PC: RigidTransform,
    name: str,
) -> RgbdSensor:
    """An `RgbdSensor` named `name` at X_PC on the geometry frame `parent_frame_id`.

    Its ``color_image`` port is an ImageRgba8U rendered on demand at SUPERSAMPLE × the image size
    (fold it with `area_average`) (the depth and label ports
    exist too and render only when evaluated; depth range 0.1 … 10 m). The query-object input is
    connected to `scene_graph`.
    """
    add_renderer(scene_graph)
    core = RenderCameraCore(RENDERER, camera_info(SUPERSAMPLE), ClippingRange(0.01, 10.0),
                            RigidTransform())
    color = ColorRenderCamera(core, show_window=False)
    depth_camera = DepthRenderCamera(core, DepthRange(0.1, 10.0))
    sensor = builder.AddNamedSystem(
        name, RgbdSensor(parent_frame_id, X_PC, color, depth_camera)
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor
