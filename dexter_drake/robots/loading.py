"""Load any robot model (URDF, SDFormat, MJCF) into a plant for the control basis.

`load_robot(path, packages)` parses the file with Drake's `Parser` and a package map, welds the
model's root link to the world (an arm user does not mean a floating base; a model that already
welds or joints itself to the world, like the UR5's URDF, is left as it is) and finalizes the
plant. Meshes Drake cannot use are handled before parsing: an .stl (for which Drake cannot build
the convex hull a collision shape needs) is converted to an .obj in the per-user cache folder
(``<cache_dir()>/meshes``, `dexter_drake.cache`; a private temporary folder, removed at exit,
where that cannot be written or others may write there), keyed by the STL's content and checked
against the hash in its first line before each use; Collada .dae
is dropped. Kinematics never depends on meshes. A link left without visuals is drawn with its
collision shapes (the converted meshes), or as a stick figure (a sphere at its origin, a rod to
each child joint) if it has none.

The `example-robot-data` PyPI package (the optional extra ``[robots]``) ships the Franka Panda,
the UR5 and Baxter used by the tests, the ``reach`` command and ``scripts/benchmarks/reach.py``
(and the UR10 of that benchmark): `example_robot(name)` gives the path, the package map and the
end frames of each.
"""

from __future__ import annotations

import atexit
import contextlib
import copy
import functools
import hashlib
import importlib.metadata
import os
import shutil
import struct
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import Cylinder, SceneGraph, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from dexter_drake.cache import writable_cache_dir
from dexter_drake.control.fields.joints import Coupler
from dexter_drake.errors import DexterDrakeError
from dexter_drake.files import FileRefusedError, read_bytes

USABLE_MESH_SUFFIXES = (".obj", ".gltf", ".glb", ".vtk")
SKELETON_RADIUS = 0.02  # m
SKELETON_COLOR = np.array([0.55, 0.6, 0.68, 1.0])


class RobotModelError(DexterDrakeError, ValueError):
    """A model file that is missing or does not parse into a robot we can command."""


@dataclass(frozen=True)
class ExampleRobot:
    """A model of the example-robot-data package: file, end frames, commanded-joint prefix."""

    relative_path: str  # under share/example-robot-data
    end_frames: tuple[str, ...]
    description: str


EXAMPLE_ROBOTS = {
    "panda": ExampleRobot("robots/panda_description/urdf/panda.urdf", ("panda_hand_tcp",),
                          "Franka Emika Panda, 7 arm joints (+2 fingers)"),
    "ur5": ExampleRobot("robots/ur_description/urdf/ur5_robot.urdf", ("tool0",),
                        "Universal Robots UR5, 6 joints"),
    "ur10": ExampleRobot("robots/ur_description/urdf/ur10_robot.urdf", ("tool0",),
                         "Universal Robots UR10, 6 joints"),
    "baxter": ExampleRobot("robots/baxter_description/urdf/baxter.urdf",
                           ("left_gripper", "right_gripper"),
                           "Rethink Baxter, two 7-joint arms (+ head pan, grippers)"),
}
EXAMPLE_ROBOT_DATA_PACKAGE = "example-robot-data"


def example_robot_data_dir() -> Path | None:
    """``share/example-robot-data`` of the installed example-robot-data wheel, or None."""
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        return None
    for f in files:
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and parts[parts.index("example-robot-data") - 1] == "share":
            root = Path(f.locate()).resolve()
            while root.name != "example-robot-data":
                root = root.parent
            return root
    return None


def example_robot(name: str) -> tuple[Path, dict[str, Path], ExampleRobot]:
    """(model path, package map, description) of example-robot-data's `name` (`EXAMPLE_ROBOTS`)."""
    if name not in EXAMPLE_ROBOTS:
        raise RobotModelError(f"unknown example robot '{name}' (known: {', '.join(EXAMPLE_ROBOTS)})")
    root = example_robot_data_dir()
    if root is None:
        raise RobotModelError("example-robot-data is not installed (pip install -e \".[robots]\")")
    robot = EXAMPLE_ROBOTS[name]
    return root / robot.relative_path, {EXAMPLE_ROBOT_DATA_PACKAGE: root}, robot


@dataclass
class LoadedRobot:
    """A finalized plant holding one robot model, welded to the world."""

    plant: MultibodyPlant
    scene_graph: SceneGraph | None
    model: ModelInstanceIndex
    path: Path
    dropped_meshes: int = 0  # visual/collision meshes Drake cannot use or convert, dropped
    skeleton_bodies: list[str] = field(default_factory=list)
    # The mimic joints of the model (URDF <mimic>, SDFormat <drake:mimic>), which Drake makes
    # coupler constraints but does not list in Python; pass them to `CommandedJoints.of`.
    couplers: tuple[Coupler, ...] = ()
    # What Drake's parser warned of while reading the model (one message each, its location
    # dropped): `parse_warning_summary` says it in one line.
    parse_warnings: list[str] = field(default_factory=list)

    def frame_names(self) -> list[str]:
        """The model's link (body) frames, the frames a task names."""
        return [self.plant.get_body(b).name() for b in self.plant.GetBodyIndices(self.model)]

    def joint_names(self) -> list[str]:
        return [self.plant.get_joint(j).name() for j in self.plant.GetJointIndices(self.model)
                if self.plant.get_joint(j).num_velocities() == 1]


def _usable_mesh(filename: str) -> bool:
    return Path(filename.split("?")[0]).suffix.lower() in USABLE_MESH_SUFFIXES


def read_stl(data: bytes) -> np.ndarray:
    """Triangles (n, 3, 3) of a binary or ASCII STL file's bytes."""
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * count:
            records = np.frombuffer(data, dtype=np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)),
                                                          ("attr", "<u2")]), count=count, offset=84)
            return records["v"].astype(float)
    words = data.decode("ascii", errors="replace").split()
    vertices = [[float(w) for w in words[i + 1:i + 4]] for i, w in enumerate(words) if w == "vertex"]
    if not vertices or len(vertices) % 3:
        raise RobotModelError("not an STL file")
    return np.array(vertices).reshape(-1, 3, 3)


MESH_FORMAT = "dexter_drake stl-to-obj 1"  # the converter's version, in each file's first line


def _private(folder: Path) -> bool:
    """Whether `folder` is this user's and no one else may write in it (a cache another user can
    write could hand us their geometry)."""
    info = folder.stat()
    return (not hasattr(os, "getuid") or info.st_uid == os.getuid()) and not info.st_mode & 0o022


@functools.cache
def mesh_cache_dir() -> Path:
    """Where converted meshes go: ``<cache_dir()>/meshes`` when it is writable and private to
    this user (`_private`), else a private temporary folder of this process (removed at exit)."""
    folder = writable_cache_dir("meshes")
    if folder is None or not _private(folder):
        folder = Path(tempfile.mkdtemp(prefix="dexter_drake_meshes_"))
        atexit.register(shutil.rmtree, folder, True)
    return folder


# The largest model or mesh file read: the largest robot description or STL mesh of
# example-robot-data is a few MB; a file larger (or a FIFO, a link to /dev/zero) is refused.
MAX_MODEL_BYTES = 256 << 20


def model_bytes(path: Path, what: str) -> bytes:
    """The contents of the model or mesh file at `path` (a regular file of at most
    `MAX_MODEL_BYTES`), or RobotModelError in one line."""
    try:
        return read_bytes(path, limit=MAX_MODEL_BYTES, what=what)
    except FileRefusedError as e:
        raise RobotModelError(str(e)) from None
    except OSError as e:
        raise RobotModelError(f"cannot read {what} {path}: {e.strerror or e}") from None


def _verified(obj: Path) -> bool:
    """Whether the converted mesh `obj` is whole and unaltered: its first line names
    `MESH_FORMAT` and the sha256 of the rest of the file, which must match."""
    try:
        data = read_bytes(obj, limit=MAX_MODEL_BYTES, what="converted mesh")
    except OSError:
        return False
    header, _, body = data.partition(b"\n")
    return header == f"# {MESH_FORMAT} sha256 {hashlib.sha256(body).hexdigest()}".encode()


def stl_as_obj(path: Path) -> Path:
    """An .obj with the STL's triangles, in `mesh_cache_dir()`, named by the sha256 of the STL's
    content; used from there only when `_verified` (else converted again), written atomically (a
    temporary file renamed), so parallel processes never read half a file."""
    data = model_bytes(path, "mesh")
    folder = mesh_cache_dir()
    obj = folder / f"{hashlib.sha256(data).hexdigest()}.obj"
    if not _verified(obj):
        triangles = read_stl(data)
        lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in triangles.reshape(-1, 3)]
        lines += [f"f {3 * k + 1} {3 * k + 2} {3 * k + 3}" for k in range(len(triangles))]
        body = ("\n".join(lines) + "\n").encode()
        temporary = None
        try:
            handle, temporary = tempfile.mkstemp(dir=folder, suffix=".tmp")
            with os.fdopen(handle, "wb") as f:
                f.write(f"# {MESH_FORMAT} sha256 {hashlib.sha256(body).hexdigest()}\n".encode() + body)
            os.replace(temporary, obj)
        except OSError as e:  # a full disk
            raise RobotModelError(f"cannot write the OBJ copy of {path.name} in {folder}: "
                                  f"{e.strerror or e}") from None
        finally:
            if temporary is not None and os.path.exists(temporary):
                os.unlink(temporary)
    return obj


def strip_unusable_meshes(text: str, base_dir: Path,
                          resolve: Callable[[str], Path | None] | None = None) -> tuple[str, int, set[str]]:
    """The URDF/SDFormat text with every mesh in a form Drake can use (module docstring).

    .stl meshes that `resolve` (URI → file) finds become .obj files; other unusable meshes are
    dropped, with their visual/collision element; relative filenames that remain become
    absolute file:// URIs (the text is parsed from a string). A link left without visuals gets copies of its
    collision elements as visuals. Returns (text, number dropped, names of links left bare).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise RobotModelError(f"not XML: {e}") from None
    dropped, bare = 0, set()
    for link in root.iter("link"):
        lost_visual = False
        for role in ("visual", "collision"):
            for element in list(link.findall(role)):
                mesh = element.find(".//mesh")
                uri = None if mesh is None else (mesh.get("filename") or mesh.findtext("uri"))
                if uri is None:
                    continue
                local = uri if "://" in uri else (base_dir / uri).resolve().as_uri()
                if not _usable_mesh(uri):
                    found = resolve(local) if resolve is not None else Path(local)
                    if uri.lower().endswith(".stl") and found is not None and Path(found).is_file():
                        local = stl_as_obj(Path(found)).as_uri()
                    else:
                        link.remove(element)
                        dropped += 1
                        lost_visual |= role == "visual"
                        continue
                if mesh.get("filename") is not None:
                    mesh.set("filename", local)
                else:
                    mesh.find("uri").text = local
        if lost_visual and not link.findall("visual"):
            for collision in link.findall("collision"):
                visual = copy.deepcopy(collision)
                visual.tag = "visual"
                visual.attrib.pop("name", None)
                link.append(visual)
            if not link.findall("visual"):
                bare.add(link.get("name"))
    return ET.tostring(root, encoding="unicode"), dropped, bare


def _check_tree(plant: MultibodyPlant, model: ModelInstanceIndex) -> None:
    """RobotModelError naming the joint that closes a kinematic loop among `model`'s joints (a
    link reached by two joint paths): `MultibodyPlant` models trees only, and its own error comes
    from Finalize as a paragraph."""
    group: dict[int, int] = {}

    def find(b: int) -> int:
        while group.setdefault(b, b) != b:
            b = group[b]
        return b

    for j in plant.GetJointIndices(model):
        joint = plant.get_joint(j)
        parent, child = joint.parent_body(), joint.child_body()
        a, b = find(int(parent.index())), find(int(child.index()))
        if a == b:
            raise RobotModelError(
                f"the joints form a kinematic loop: joint '{joint.name()}' joins links "
                f"'{parent.name()}' and '{child.name()}', already joined by other joints "
                f"(Drake models only trees of joints; see its troubleshooting page on loops)")
        group[a] = b


def _weld_roots(plant: MultibodyPlant, model: ModelInstanceIndex) -> None:
    """Weld each body of `model` that no joint moves (a free root) to the world."""
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices()}
    roots = [b for b in plant.GetBodyIndices(model) if b not in children]
    if len(roots) > 1:
        names = ", ".join(plant.get_body(b).name() for b in roots)
        raise RobotModelError(f"the model has {len(roots)} unconnected root links ({names})")
    for b in roots:
        plant.WeldFrames(plant.world_frame(), plant.get_body(b).body_frame())


def _add_skeleton(plant: MultibodyPlant, model: ModelInstanceIndex, bare: set[str]) -> list[str]:
    """Illustration shapes for links without visuals: a sphere at each origin, a rod to children."""
    drawn = []
    for j in plant.GetJointIndices(model):
        joint = plant.get_joint(j)
        parent = joint.parent_body()
        if parent.name() not in bare or parent.index() == plant.world_body().index():
            continue
        # The child joint's origin in the parent body: X_PF of the joint's parent frame.
        p_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame().translation()
        length = float(np.linalg.norm(p_PF))
        if length > 1e-4:
            z = p_PF / length
            R = RotationMatrix.MakeFromOneVector(z, 2)
            plant.RegisterVisualGeometry(parent, RigidTransform(R, p_PF / 2),
                                         Cylinder(0.6 * SKELETON_RADIUS, length),
                                         f"skeleton_rod_{joint.name()}", SKELETON_COLOR)
    for b in plant.GetBodyIndices(model):
        body = plant.get_body(b)
        if body.name() in bare:
            plant.RegisterVisualGeometry(body, RigidTransform(), Sphere(SKELETON_RADIUS),
                                         f"skeleton_{body.name()}", SKELETON_COLOR)
            drawn.append(body.name())
    return drawn


def load_robot(path, packages: dict[str, Path] | None = None, scene_graph: SceneGraph | None = None,
               time_step: float = 0.0) -> LoadedRobot:
    """Parse the model at `path` into a new finalized plant, its root welded to the world.

    packages: package name → directory for ``package://`` URIs. scene_graph: register the plant's
    geometry there (for φ_obs and Meshcat); without it the plant is kinematics only. Raises
    RobotModelError (one line) for a missing or unparsable file, or joints that form a loop.
    Drake's parse warnings are kept in `LoadedRobot.parse_warnings` and logged (the "drake"
    logger) as one line, `parse_warning_summary`.
    """
    path = Path(path)
    if not path.is_file():
        if path.exists():
            model_bytes(path, "model file")  # a FIFO, a device, a directory: refused as such
        raise RobotModelError(f"model file not found: {path}")
    plant = MultibodyPlant(time_step)
    if scene_graph is not None:
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    parser = Parser(plant)
    for name, directory in (packages or {}).items():
        if not Path(directory).is_dir():
            raise RobotModelError(f"package '{name}': no directory {directory}")
        parser.package_map().Add(name, str(directory))
    suffix = path.suffix.lower().lstrip(".")
    warned: list[str] = []
    try:
        with _drake_warnings(warned):
            models, mimics, dropped, bare = _parse(parser, path, suffix)
    except (RuntimeError, UnicodeDecodeError) as e:
        # Drake names a model parsed from text "<literal-string>.urdf": name the file instead.
        first = str(e).splitlines()[0].replace(f"<literal-string>.{suffix}", path.name)
        raise RobotModelError(f"cannot parse {path}: {first}") from None
    if len(models) != 1:
        raise RobotModelError(f"{path.name} holds {len(models)} models; expected one robot")
    model = models[0]
    _check_tree(plant, model)
    _weld_roots(plant, model)
    skeleton = _add_skeleton(plant, model, bare) if scene_graph is not None else []
    try:
        plant.Finalize()
    except RuntimeError as e:
        raise RobotModelError(f"cannot model {path.name}: {str(e).splitlines()[0]}") from None
    couplers = _couplers(plant, model, mimics)
    if warned:  # one line where Drake would have printed one per warning
        import logging

        logging.getLogger("drake").warning(parse_warning_summary(warned, path.name))
    return LoadedRobot(plant, scene_graph, model, path, dropped, skeleton, couplers, warned)


def _parse(parser: Parser, path: Path, suffix: str) -> tuple[list, list, int, set]:
    """The model instances parsed from `path`, its mimic elements, the meshes dropped and the
    bodies left bare (`strip_unusable_meshes`)."""
    if suffix not in ("urdf", "sdf", "xml"):
        return parser.AddModels(str(path)), [], 0, set()
    package_map = parser.package_map()

    def resolve(uri: str) -> Path | None:
        try:
            if uri.startswith("file://"):
                return Path(uri[len("file://"):])
            return Path(package_map.ResolveUrl(uri))
        except RuntimeError:
            return None

    try:
        text = model_bytes(path, "model file").decode("utf-8")
    except UnicodeDecodeError as e:
        raise RobotModelError(f"model file {path} is not UTF-8 text (byte {e.start})") from None
    text, dropped, bare = strip_unusable_meshes(text, path.parent, resolve)
    if suffix == "urdf":
        text = drop_fixed_mimics(text)
    models = parser.AddModelsFromString(text, "xml" if suffix == "xml" else suffix)
    return models, mimic_elements(text), dropped, bare


@contextlib.contextmanager
def _drake_warnings(messages: list[str]):
    """While the block runs, the warnings Drake logs (the parser's: unused tags, inertias it
    corrects, transmissions it ignores) go to `messages`, their first line without the file
    location, instead of stderr (`load_robot` then logs them as one line)."""
    import logging

    class Collect(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            lines = record.getMessage().strip().splitlines() or [""]
            messages.append(lines[0].split(" warning: ", 1)[-1])

    log = logging.getLogger("drake")
    saved = log.level, log.propagate, log.handlers
    log.handlers = [Collect(logging.WARNING)]  # the only one: no other handler sees them one by one
    log.setLevel(logging.WARNING)
    log.propagate = False
    try:
        yield
    finally:
        log.setLevel(saved[0])
        log.propagate, log.handlers = saved[1], saved[2]


def parse_warning_summary(warnings: list[str], name: str, kinds: int = 2) -> str:
    """One line for Drake's parser's `warnings` about the model `name`: how many, and the
    `kinds` most frequent (each its text to the first full stop or colon) with their counts."""
    from collections import Counter

    counted = Counter(w.split(". ")[0].split(": ")[0].rstrip(".") for w in warnings)
    shown = "; ".join(f"{n} x {text}" for text, n in counted.most_common(kinds))
    more = f"; {len(counted) - kinds} other kinds" if len(counted) > kinds else ""
    return (f"Drake's parser warned {len(warnings)} times about {name} ({shown}{more}); the model is "
            f"used as Drake reads it")


def drop_fixed_mimics(text: str) -> str:
    """A URDF's text without the couplings Drake's parser rejects though they move nothing: the
    ``<mimic>`` of a fixed joint or of a joint mimicking a fixed one ("which has 0 DOF cannot
    mimic"; Talos's grippers), and a ``<transmission>`` naming a joint the model does not have
    (Talos's single-arm model). Unchanged where there is none, or where the text does not parse
    (Drake then says why).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return text
    joints = root.findall("joint")
    fixed = {j.get("name") for j in joints if j.get("type") == "fixed"}
    names = {j.get("name") for j in joints}
    changed = False
    for joint in joints:
        for mimic in joint.findall("mimic"):
            if joint.get("name") in fixed or mimic.get("joint") in fixed:
                joint.remove(mimic)
                changed = True
    for transmission in root.findall("transmission"):
        if any(j.get("name") not in names for j in transmission.findall("joint")):
            root.remove(transmission)
            changed = True
    return ET.tostring(root, encoding="unicode") if changed else text


def mimic_elements(text: str) -> list[tuple[str, str, float, float]]:
    """(follower, leader, multiplier, offset) of each joint's ``<mimic>`` (URDF) or
    ``<drake:mimic>`` (SDFormat) element in a model's text: q_follower = multiplier·q_leader + offset."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return []
    found = []
    for joint in root.iter("joint"):
        for element in joint:
            if isinstance(element.tag, str) and element.tag.split("}")[-1].split(":")[-1] == "mimic":
                found.append((joint.get("name"), element.get("joint"),
                              float(element.get("multiplier", 1.0)), float(element.get("offset", 0.0))))
    return found


def _couplers(plant: MultibodyPlant, model, mimics) -> tuple[Coupler, ...]:
    couplers = []
    for follower, leader, ratio, offset in mimics:
        if not (plant.HasJointNamed(follower, model) and plant.HasJointNamed(leader, model)):
            continue
        joints = plant.GetJointByName(follower, model), plant.GetJointByName(leader, model)
        if all(j.num_velocities() == 1 for j in joints):  # a fixed joint's mimic means nothing
            couplers.append(Coupler(*joints, ratio, offset))
    return tuple(couplers)
