"""The inspected box with a barcode label on its robot-facing side (Sec. VI-C, Fig. 9).

models/sdf/box.sdf is the box with the default "ROBOT" label (a textured OBJ quad committed under
models/sdf/barcodes/). For any other label the box is parsed from that same SDF text with the mesh
URI swapped for a quad written by `barcodes.write_textured_quad` into a per-process folder under
the system's temporary directory (`tempfile.mkdtemp`, removed at exit): neither the package (which
may be installed read-only) nor the home folder (which may be missing) is written.

Label frame Q (see box.sdf): centred on the box's -x face, 0.5 mm proud of it, +z_Q = -x_B (the
outward normal, toward the robot), +y_Q = +z_B (up), +x_Q = -y_B (the robot's right), so the
pattern reads left to right as seen from the robot and its bars are vertical.
"""

from __future__ import annotations

import atexit
import hashlib
import math
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.tree import ModelInstanceIndex

from dexter_drake.dexter.paths import MODELS_DIR
from dexter_drake.dexter.scenario import BOX_SIZE
from dexter_drake.perception.barcodes import BAR_HEIGHT_FRACTION, Pattern, write_textured_quad

BOX_SDF = MODELS_DIR / "box.sdf"
DEFAULT_LABEL_URI = "barcodes/barcode_robot.obj"
DEFAULT_LABEL = "ROBOT"
LABEL_PROUD_M = 0.0005  # the quad's offset in front of the face, m (clear of z-fighting)
X_BQ = RigidTransform(
    RollPitchYaw(math.pi / 2, 0.0, -math.pi / 2), [-BOX_SIZE[0] / 2 - LABEL_PROUD_M, 0.0, 0.0]
)

_cache: dict[tuple, Path] = {}
_cache_dir: Path | None = None


def _label_cache_dir() -> Path:
    global _cache_dir
    if _cache_dir is None:
        _cache_dir = Path(tempfile.mkdtemp(prefix="dexter_drake_labels_"))
        atexit.register(shutil.rmtree, _cache_dir, True)
    return _cache_dir


def _pattern_key(pattern: Pattern) -> tuple:
    return (pattern.name, pattern.intervals, pattern.size_mm)


def label_mesh(pattern: Pattern) -> Path:
    """Path of an OBJ quad textured with `pattern` (the committed one for the default label)."""
    key = _pattern_key(pattern)
    if key not in _cache:
        digest = hashlib.sha1(repr(key).encode()).hexdigest()[:12]
        _cache[key] = write_textured_quad(pattern, _label_cache_dir(), f"barcode_{digest}")
    return _cache[key]


def box_sdf(pattern: Pattern, mass_kg: float | None = None) -> str:
    """box.sdf's text with its label quad replaced by one textured with `pattern`, and (given
    `mass_kg`) its mass and inertia scaled to that mass (the same solid box, denser)."""
    text = BOX_SDF.read_text()
    if DEFAULT_LABEL_URI not in text:
        raise RuntimeError(f"{BOX_SDF} no longer references {DEFAULT_LABEL_URI}")
    text = text.replace(DEFAULT_LABEL_URI, label_mesh(pattern).as_uri())
    if mass_kg is not None:
        match = re.search(r"<mass>([0-9.eE+-]+)</mass>", text)
        scale = mass_kg / float(match.group(1))
        text = text.replace(match.group(0), f"<mass>{mass_kg!r}</mass>")
        text = re.sub(r"<(i[xyz]{2})>([0-9.eE+-]+)</\1>",
                      lambda m: f"<{m.group(1)}>{float(m.group(2)) * scale!r}</{m.group(1)}>", text)
    return text


def add_labelled_box(parser: Parser, pattern: Pattern, mass_kg: float | None = None) -> ModelInstanceIndex:
    """Add the box carrying `pattern` on its robot-facing side (of `mass_kg`, None: box.sdf's
    0.6 kg); returns its model instance."""
    if pattern.frequency_class == "high" and pattern.name == DEFAULT_LABEL and mass_kg is None:
        return parser.AddModels(url="package://dexter_models/box.sdf")[0]
    return parser.AddModelsFromString(box_sdf(pattern, mass_kg), "sdf")[0]


def label_corners_Q(pattern: Pattern) -> np.ndarray:
    """The label square's corners in Q (4 × 3, m): top-left, top-right, bottom-right, bottom-left
    as seen from the robot (the order `classifier.scanline_from_corners` expects)."""
    h = 0.5e-3 * pattern.size_mm
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def label_corners_W(X_WB: RigidTransform, pattern: Pattern) -> np.ndarray:
    """The label's corners in the world (4 × 3, m) for the box at pose X_WB."""
    X_WQ = X_WB @ X_BQ
    return np.array([X_WQ.multiply(p_QC) for p_QC in label_corners_Q(pattern)])


def barcode_corners_Q(pattern: Pattern) -> np.ndarray:
    """The printed bars' quadrilateral in Q (4 × 3, m), first bar to last, top to bottom:
    top-left, top-right, bottom-right, bottom-left as seen from the robot (what
    `perception.reader` finds). The printed area is centred on the square; bars span its middle
    `BAR_HEIGHT_FRACTION`."""
    w = 0.5e-3 * pattern.printed_width_mm
    h = 0.5e-3 * BAR_HEIGHT_FRACTION * pattern.size_mm
    return np.array([[-w, h, 0.0], [w, h, 0.0], [w, -h, 0.0], [-w, -h, 0.0]])
