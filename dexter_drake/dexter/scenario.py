"""The scenario: what is on the table, where, and how the simulation runs — data, loadable from YAML.

A scenario file is read with `pydrake.common.yaml.yaml_load_typed` (the HardwareStation pattern of
RussTedrake/manipulation), so a new experiment is a new YAML file, not a new code path::

    plant_config: {time_step: 0.001}
    seed: 3
    box_position: [0.65, 0.02, 0.80]
    box_yaw: 0.1
    barcode: ROBOT

The plant's settings are Drake's own `MultibodyPlantConfig` (``plant_config``; a file sets any of
its fields and the others keep `default_plant_config`'s). Starting scenarios ship with the package
(`SCENARIOS_DIR`, the repository's ``scenarios/`` folder; `shipped_scenarios`).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the fields' types as types.
import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_load, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

from dexter_drake.dexter.dh import WAM_Q_MAX, WAM_Q_MIN
from dexter_drake.dexter.paths import SCENARIOS_DIR
from dexter_drake.errors import DexterDrakeError
from dexter_drake.perception.barcodes import label_pattern

# The paper's start posture is the one φ_rom converges to: the centre of every joint's range
# (Eq. 7's centre read as (q_max + q_min) / 2).
ROM_CENTRE = [float(x) for x in (WAM_Q_MIN + WAM_Q_MAX) / 2]
# The ROM centre is a singular WAM posture (j2 = 0 aligns the j1 and j3 axes, κ_m = 0). The default
# start posture pitches both shoulders forward (j2 = 0.8 rad): the hands wait above the table's
# front corners, outside the cameras' view of the middle of the table.
READY = [ROM_CENTRE[0], 0.8, *ROM_CENTRE[2:]]
# Head aimed at the middle of the table (box centre at (0.65, 0, 0.80) m).
HEAD_ON_TABLE = [0.0, 0.82]
# The head's joint limits (pan, tilt), rad: models/sdf/head.sdf's.
HEAD_Q_MIN = (-1.4, -0.6)
HEAD_Q_MAX = (1.4, 1.3)

TABLE_TOP_Z = 0.70
TABLE_CENTRE_XY = (0.75, 0.0)
# x (depth), y (width), z (height), m; the robot-facing side is widened to carry the barcode labels
# at Table I's periods (docs/deviations.md, models/sdf/box.sdf).
BOX_SIZE = (0.12, 0.20, 0.20)
# The one-handed grasp's cube, x, y, z, m (models/sdf/small_object.sdf).
SMALL_OBJECT_SIZE = (0.07, 0.07, 0.07)
# The table top's extent, depth (x) and width (y), m (models/sdf/table.sdf: 0.8 m × 1.2 m).
TABLE_SIZE_XY = (0.8, 1.2)


@dataclass(frozen=True)
class PlacementLimits:
    """Where an object on the table may start: resting on the table top, all of it over the top,
    none of it in the robot's base.

    An object's start pose is its centre (x, y, z) and a yaw about the vertical. It rests on the
    table when its centre is half its height above the top (`TABLE_TOP_Z`), within
    `resting_tolerance_m`: lower, it starts inside the table top (or under the table), where the
    contact solver pushes it out violently or not at all; higher, it starts in the air and falls.
    Its footprint (the rectangle of its corners, turned by the yaw) must lie within the table
    top's extent (`TABLE_CENTRE_XY` ± `TABLE_SIZE_XY` / 2): an overhanging object tips over the
    edge, and one far away (1000 km, 1e308 m) is nowhere the robot works and overflows the
    simulation's arithmetic. The robot's base region (`robot_base_x`, `robot_base_y`: the torso
    column and the shoulder plate of models/sdf/dexter.sdf, x ∈ [−0.20, 0.10] m, y ∈ [−0.06,
    0.06] m, with 5 cm to spare) is checked on its own so that an object placed inside the robot
    is named as such; with the table's front edge at x = 0.35 m, an object on the table is clear
    of it. Every default and seeded placement (the stated workspace, `dexter.workspace`) lies well
    inside these limits.
    """

    table_x: tuple[float, float] = (TABLE_CENTRE_XY[0] - TABLE_SIZE_XY[0] / 2,
                                    TABLE_CENTRE_XY[0] + TABLE_SIZE_XY[0] / 2)
    table_y: tuple[float, float] = (TABLE_CENTRE_XY[1] - TABLE_SIZE_XY[1] / 2,
                                    TABLE_CENTRE_XY[1] + TABLE_SIZE_XY[1] / 2)
    table_top_z: float = TABLE_TOP_Z
    resting_tolerance_m: float = 0.01
    robot_base_x: tuple[float, float] = (-0.25, 0.15)
    robot_base_y: tuple[float, float] = (-0.11, 0.11)

    def check(self, name: str, position: list[float], yaw: float, size: tuple[float, ...],
              what: str) -> None:
        """Raise ScenarioError naming the field `name` unless the object `what` of `size` (x, y, z,
        m) with its centre at `position` and turned by `yaw` (rad) starts within the limits."""
        x, y, z = (float(v) for v in position)
        shown = "[" + ", ".join(f"{float(v):g}" for v in position) + "]"
        # The footprint's half extents along the world's axes (the yawed rectangle's bounding box).
        c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
        hx = c * size[0] / 2 + s * size[1] / 2
        hy = s * size[0] / 2 + c * size[1] / 2
        (bx0, bx1), (by0, by1) = self.robot_base_x, self.robot_base_y
        if x + hx > bx0 and x - hx < bx1 and y + hy > by0 and y - hy < by1:
            raise ScenarioError(f"scenario field '{name}' {shown} puts the {what} inside the robot's "
                                f"base (x in [{bx0:g}, {bx1:g}] m, y in [{by0:g}, {by1:g}] m)")
        (tx0, tx1), (ty0, ty1) = self.table_x, self.table_y
        if not (tx0 <= x - hx and x + hx <= tx1 and ty0 <= y - hy and y + hy <= ty1):
            raise ScenarioError(f"scenario field '{name}' {shown} puts the {what} off the table top "
                                f"(its footprint must lie within x in [{tx0:g}, {tx1:g}] m, "
                                f"y in [{ty0:g}, {ty1:g}] m)")
        rest = self.table_top_z + size[2] / 2
        if abs(z - rest) > self.resting_tolerance_m:
            where = "in or under the table top" if z < rest else "in the air above the table"
            raise ScenarioError(f"scenario field '{name}' {shown} puts the {what} {where}: resting "
                                f"on the table its centre is at z = {rest:g} m "
                                f"(± {self.resting_tolerance_m:g} m)")


PLACEMENT_LIMITS = PlacementLimits()


def footprint(position: list[float], yaw: float, size: tuple[float, ...]) -> list[tuple[float, float]]:
    """The corners (x, y) of an object's footprint on the table: its x-y rectangle of `size`
    centred at `position`, turned by `yaw` about the vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    x, y = float(position[0]), float(position[1])
    return [(x + c * u - s * v, y + s * u + c * v)
            for u, v in ((sx * size[0] / 2, sy * size[1] / 2)
                         for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)))]


def footprints_overlap(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> bool:
    """Whether two convex footprints (corners in order) share area: no edge normal of either
    separates them (the separating axis theorem); touching edges do not overlap."""
    for corners in (a, b):
        for (x0, y0), (x1, y1) in zip(corners, corners[1:] + corners[:1], strict=True):
            nx, ny = y1 - y0, x0 - x1
            pa = [nx * x + ny * y for x, y in a]
            pb = [nx * x + ny * y for x, y in b]
            if max(pa) <= min(pb) + 1e-12 or max(pb) <= min(pa) + 1e-12:
                return False
    return True


# The plant's time step range a scenario may set, s (below: slow for nothing; above: the WAMs'
# joint PD and the grasp's contacts go unstable).
TIME_STEP_RANGE = (1e-4, 1e-2)
# The controllers' sample period a scenario may set, s (above: the law reacts too late to contact).
CONTROL_PERIOD_RANGE = (1e-3, 2e-2)
DEFAULT_CONTROL_PERIOD = 0.010  # s: docs/plant_settings.md
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
DISCRETE_CONTACT_APPROXIMATIONS = ("tamsi", "sap", "similar", "lagged")


class ScenarioError(DexterDrakeError, ValueError):
    """A scenario that cannot be built: malformed file, bad value, configuration out of range."""


def default_plant_config() -> MultibodyPlantConfig:
    """The station's plant: discrete at 5 ms, SAP contact solver, hydroelastic contact where both
    geometries have hydroelastic properties and point contact elsewhere; every other field is
    MultibodyPlantConfig's default. (5 ms rather than 2: measured side by side on the grasp map's
    poses, docs/plant_settings.md.)"""
    return MultibodyPlantConfig(
        time_step=5e-3,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
    )


@dataclass
class Scenario:
    """One simulated set-up of Dexter, the table and the objects on it.

    Positions are p_WO of each object's centre in the world frame (floor, +x toward the table).
    Joint positions are radians, arms ordered j1 … j7, head (pan, tilt).
    """

    # The plant's settings (time_step in s, the contact model and solver): Drake's config struct.
    plant_config: MultibodyPlantConfig = field(default_factory=default_plant_config)
    # The controllers' sample period, s: the primitives, the composer and the logs run at it.
    control_period: float = DEFAULT_CONTROL_PERIOD
    seed: int = 0
    # Dexter's model: a package:// URL or a file path (relative paths are read from the cwd).
    robot_model: str = "package://dexter_models/dexter.sdf"
    box: bool = True
    box_position: list[float] = field(
        default_factory=lambda: [0.65, 0.0, TABLE_TOP_Z + BOX_SIZE[2] / 2]
    )
    box_yaw: float = 0.0
    # The label on the box's robot-facing side: one of Fig. 9's nine names (LOW-1 … LOW-3, A, B, C,
    # ROBOT, DEXTER, AMHERST) or any Code 39 text of up to 8 characters (barcodes.label_pattern).
    barcode: str = "ROBOT"
    # Other Code 39 texts a custom label must also fit (the texts it is classified among): the
    # label's module is chosen for the longest (barcodes.label_pattern), so all share it.
    barcode_candidates: list[str] = field(default_factory=list)
    # Faults a user may inject: the box's mass (None: box.sdf's 0.6 kg) and a factor on the
    # table top's friction coefficients (models/sdf/table.sdf: mu 0.5 dynamic, 0.6 static).
    box_mass_kg: float | None = None
    table_friction_scale: float = 1.0
    small_object: bool = False
    # The 7 cm cube for one-handed grasps (experiments/one_handed.py): near the table's front edge
    # in front of the left hand, yawed to face the hand's natural approach (clear of the box).
    small_object_position: list[float] = field(default_factory=lambda: [0.41, 0.25, 0.735])
    small_object_yaw: float = -0.52
    left_arm_q: list[float] = field(default_factory=lambda: list(READY))
    right_arm_q: list[float] = field(default_factory=lambda: list(READY))
    head_q: list[float] = field(default_factory=lambda: list(HEAD_ON_TABLE))
    cameras: bool = False

    @property
    def time_step(self) -> float:
        """The plant's (and the joint-velocity integrator's) period, s: ``plant_config.time_step``."""
        return self.plant_config.time_step

    def with_time_step(self, time_step: float) -> "Scenario":
        """A copy of this scenario whose plant steps every `time_step` s."""
        plant_config = copy.deepcopy(self.plant_config)
        plant_config.time_step = time_step
        return dataclasses.replace(self, plant_config=plant_config)

    def __eq__(self, other: object) -> bool:
        # MultibodyPlantConfig has no value equality of its own: compare its fields' YAML form.
        if other.__class__ is not self.__class__:
            return NotImplemented
        return all(_comparable(getattr(self, f.name)) == _comparable(getattr(other, f.name))
                   for f in dataclasses.fields(self))

    def validate(self) -> None:  # noqa: C901
        """Raise ScenarioError naming the first field that is out of range or malformed (of
        another type than its declared one included: a text is not a list, a bool not a number);
        the box and the small object (when present) must start within `PLACEMENT_LIMITS` and
        clear of each other, the head within its joint limits."""
        for f in dataclasses.fields(self):
            _check_type(f.name, getattr(self, f.name), f.type)
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, list) else [value]
            for v in values:
                if isinstance(v, float) and not math.isfinite(v):
                    raise ScenarioError(f"scenario field '{f.name}' is not finite: {value}")
        if not self.robot_model.startswith("package://") and not Path(self.robot_model).is_file():
            raise ScenarioError(f"robot model file not found: {self.robot_model}")
        if self.box_mass_kg is not None and not 0.05 <= self.box_mass_kg <= 6.0:
            raise ScenarioError(f"box_mass_kg {self.box_mass_kg} is outside [0.05, 6] kg "
                                "(the hands' payload)")
        if not 0.05 <= self.table_friction_scale <= 2.0:
            raise ScenarioError(f"table_friction_scale {self.table_friction_scale} is outside [0.05, 2]")
        config = self.plant_config
        if not isinstance(config, MultibodyPlantConfig):
            raise ScenarioError(f"plant_config must be a MultibodyPlantConfig, got {type(config).__name__}")
        lo, hi = TIME_STEP_RANGE
        if not lo <= config.time_step <= hi:
            raise ScenarioError(f"plant_config.time_step {config.time_step} s is outside [{lo}, {hi}] s")
        if config.contact_model not in CONTACT_MODELS:
            raise ScenarioError(f"plant_config.contact_model {config.contact_model!r} is not one of "
                                f"{', '.join(CONTACT_MODELS)}")
        if config.discrete_contact_approximation not in DISCRETE_CONTACT_APPROXIMATIONS:
            raise ScenarioError(f"plant_config.discrete_contact_approximation "
                                f"{config.discrete_contact_approximation!r} is not one of "
                                f"{', '.join(DISCRETE_CONTACT_APPROXIMATIONS)}")
        lo, hi = CONTROL_PERIOD_RANGE
        if isinstance(self.control_period, bool) or not isinstance(self.control_period, int | float) \
                or not lo <= self.control_period <= hi:
            raise ScenarioError(f"control_period {self.control_period!r} s is outside [{lo}, {hi}] s")
        if self.control_period < config.time_step:
            raise ScenarioError(f"control_period {self.control_period} s is shorter than the plant's "
                                f"time_step {config.time_step} s")
        for name in ("penetration_allowance", "stiction_tolerance"):
            value = getattr(config, name)
            if not (math.isfinite(value) and value > 0):
                raise ScenarioError(f"plant_config.{name} must be a positive number, got {value}")
        for name, n in (("box_position", 3), ("small_object_position", 3), ("left_arm_q", 7),
                        ("right_arm_q", 7), ("head_q", 2)):
            if len(getattr(self, name)) != n:
                raise ScenarioError(f"scenario field '{name}' needs {n} numbers, "
                                    f"got {len(getattr(self, name))}")
        if self.box:
            PLACEMENT_LIMITS.check("box_position", self.box_position, self.box_yaw, BOX_SIZE, "box")
        if self.small_object:
            PLACEMENT_LIMITS.check("small_object_position", self.small_object_position,
                                   self.small_object_yaw, SMALL_OBJECT_SIZE, "small object")
        if self.box and self.small_object and footprints_overlap(
                footprint(self.box_position, self.box_yaw, BOX_SIZE),
                footprint(self.small_object_position, self.small_object_yaw, SMALL_OBJECT_SIZE)):
            raise ScenarioError("scenario field 'small_object_position' puts the small object inside "
                                "the box (their footprints on the table overlap)")
        try:
            label_pattern(self.barcode, self.barcode_candidates)
        except ValueError as e:
            raise ScenarioError(f"barcode {self.barcode!r}: {e}") from None
        for name in ("left_arm_q", "right_arm_q"):
            for i, (q, lo, hi) in enumerate(zip(getattr(self, name), WAM_Q_MIN, WAM_Q_MAX,
                                                strict=True)):
                if not lo <= q <= hi:
                    raise ScenarioError(f"{name} j{i + 1} = {q} rad is outside the joint "
                                        f"limits [{lo}, {hi}]")
        for joint, q, lo, hi in zip(("pan", "tilt"), self.head_q, HEAD_Q_MIN, HEAD_Q_MAX, strict=True):
            if not lo <= q <= hi:
                raise ScenarioError(f"head_q {joint} = {q} rad is outside the head's joint limits "
                                    f"[{lo}, {hi}]")


def _type_name(kind) -> str:
    return {bool: "true or false", int: "an integer", float: "a number", str: "a text"}.get(
        kind, getattr(kind, "__name__", str(kind)))


def _check_type(name: str, value, kind) -> None:
    """ScenarioError unless `value` of the field `name` is of its declared type `kind` (bool,
    int, float (an int too), str, T | None, list[T], a class)."""
    import types
    import typing

    args = typing.get_args(kind)
    if isinstance(kind, types.UnionType):
        if value is None and type(None) in args:
            return
        kind = next(a for a in args if a is not type(None))
        args = typing.get_args(kind)
    if typing.get_origin(kind) is list:
        if not isinstance(value, list):
            items = {float: "numbers", str: "texts"}.get(args[0], "values")
            raise ScenarioError(f"scenario field '{name}' must be a list of {items}, got {value!r}")
        for item in value:
            _check_type(name, item, args[0])
        return
    numeric = kind is float and isinstance(value, int | float)
    if isinstance(value, bool) and kind is not bool or not (numeric or isinstance(value, kind)):
        raise ScenarioError(f"scenario field '{name}' must be {_type_name(kind)}, got {value!r}")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file; any problem is a one-line ScenarioError."""
    return load_scenario_and_fields(path)[0]


def scenario_path(name: str | Path) -> Path:
    """The scenario file `name` names: a path, else the name of a shipped scenario
    (`shipped_scenarios`: ``yawed_box`` or ``yawed_box.yaml``); ScenarioError for neither."""
    path = Path(name)
    if path.exists() or path.parent != Path("."):
        return path
    shipped = shipped_scenarios()
    stem = path.stem if path.suffix == ".yaml" else path.name
    if stem in shipped:
        return shipped[stem]
    raise ScenarioError(f"scenario file not found: {path} (nor a shipped scenario: "
                        f"{', '.join(shipped)})")


# The largest scenario file read: a scenario is a page of YAML.
MAX_SCENARIO_BYTES = 1 << 20


def load_scenario_and_fields(path: str | Path) -> tuple[Scenario, frozenset[str]]:
    """`load_scenario` and the names of the fields the file sets (the others keep their defaults,
    e.g. so that a seed may draw the box pose the file leaves open). `path` may be a shipped
    scenario's name (`scenario_path`); the file must be a regular file of at most
    `MAX_SCENARIO_BYTES`."""
    from dexter_drake.files import FileRefusedError, read_text

    path = scenario_path(path)
    try:
        text = read_text(path, limit=MAX_SCENARIO_BYTES, what="scenario")
    except FileRefusedError as e:
        raise ScenarioError(str(e)) from None
    except FileNotFoundError:
        raise ScenarioError(f"scenario file not found: {path}") from None
    except OSError as e:
        raise ScenarioError(f"cannot read scenario {path}: {e.strerror or e}") from None
    try:
        data = yaml_load(data=text)
        if isinstance(data, dict) and "time_step" in data:
            raise ScenarioError(f"malformed scenario {path}: 'time_step' is not a top-level field; "
                                f"write plant_config: {{time_step: {data['time_step']}}}")
        for f in dataclasses.fields(Scenario):  # yaml_load_typed takes a text for a list of its letters
            if isinstance(data, dict) and f.name in data and "list" in str(f.type) \
                    and not isinstance(data[f.name], list):
                raise ScenarioError(f"scenario field '{f.name}' must be a list, got {data[f.name]!r}")
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except ScenarioError:
        raise
    except Exception as e:  # yaml_load(_typed) raise RuntimeError/TypeError with long texts
        first_line = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ScenarioError(f"malformed scenario {path}: {first_line}") from None
    scenario.validate()
    return scenario, frozenset(data) if isinstance(data, dict) else frozenset()


def shipped_scenarios() -> dict[str, Path]:
    """The starting scenarios shipped with the package, by name (file stem): ``default``, …"""
    return {p.stem: p for p in sorted(SCENARIOS_DIR.glob("*.yaml"))}


def _comparable(value: object) -> object:
    return repr(value) if isinstance(value, MultibodyPlantConfig) else value
