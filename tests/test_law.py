"""Control-law strings and the ◁ operator."""

from __future__ import annotations

import pytest

from dexter_drake.control.law.language import CG, R1, R2, R3, LawError, parse_law


def test_paper_laws():
    assert R1.names == ("rom", "kc", "pos", "obs")
    assert R1.priority_order == ("obs", "pos", "kc", "rom")  # rightmost is most superior
    assert R2.names == ("rom", "kc", "obs")
    assert R3.names == ("rom", "kc", "vc", "obs")
    assert CG.priority_order[0] == "wc"  # φ_cg = φ_R2 ◁ φ_wc: φ_wc above all of R2


def test_python_operator_matches_string():
    rom, kc, pos, obs = (parse_law(n) for n in ("rom", "kc", "pos", "obs"))
    assert rom << kc << pos << obs == R1
    assert parse_law("rom ◁ kc ◁ pos ◁ obs") == R1
    assert str(R1) == "rom <| kc <| pos <| obs"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty control law"),
        ("   ", "empty control law"),
        ("rom <| foo", "unknown controller 'foo'"),
        ("rom <| <| kc", "missing controller"),
        ("rom <|", "missing controller"),
        ("rom <| k-c", "bad token 'k-c'"),
        ("kc <| kc", "repeated"),
    ],
)
def test_bad_laws_name_the_problem(text, message):
    with pytest.raises(LawError, match=message):
        parse_law(text)


def test_the_public_api_and_no_robot_names_in_controllers():
    """`from dexter_drake.control import …` gives the law and composer API and the primitive
    classes; no module of controllers/ imports Dexter's names (dexter_drake.dexter.robot)."""
    from pathlib import Path

    import dexter_drake.control as api

    for name in ("parse_law", "add_law", "NullspaceComposer", "prioritized_velocity", "prioritized_solve",
                 "ManipulabilityController", "PositionController", "RangeOfMotionController",
                 "VisualConditioningController", "CollisionAvoidance", "WrenchClosure"):
        assert hasattr(api, name), name
    for module in Path(api.__file__).parent.glob("*.py"):
        imports = [line.strip() for line in module.read_text().splitlines()
                   if line.strip().startswith(("from dexter_drake", "import dexter_drake"))]
        base = ("from dexter_drake.control", "from dexter_drake.errors", "from dexter_drake.cache")
        assert all(line.startswith(base) for line in imports), module.name


def test_named_instances_parse_and_keep_their_keys():
    from dexter_drake.control.law.language import split_instance

    law = parse_law("rom <| kc <| orient[panda_hand_tcp] <| pos[panda_hand_tcp]")
    assert law.names == ("rom", "kc", "orient[panda_hand_tcp]", "pos[panda_hand_tcp]")
    assert law.priority_order[0] == "pos[panda_hand_tcp]"
    assert law.primitives == ("rom", "kc", "orient", "pos")
    assert split_instance("pos[left_gripper]") == ("pos", "left_gripper")
    assert split_instance("kc") == ("kc", None)
    two = parse_law("pos[left_gripper] <| pos[right_gripper] <| pos")  # differing instances
    assert two.priority_order == ("pos", "pos[right_gripper]", "pos[left_gripper]")
    assert parse_law("kc ◁ pos[a]") == parse_law("kc") << parse_law("pos[a]")
    assert str(two) == "pos[left_gripper] <| pos[right_gripper] <| pos"
    assert parse_law("rom <| kc <| pos <| obs") == R1  # plain laws unchanged


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("pos <| pos", "repeated in law 'pos <| pos': pos"),
        ("pos[a] <| kc <| pos[a]", r"repeated .*: pos\[a\]"),
        ("rom <| foo[a]", r"unknown controller 'foo' in 'foo\[a\]'"),
        ("rom <| pos[a b]", r"bad token 'pos\[a b\]'"),
        ("rom <| pos[]", r"bad token 'pos\[\]'"),
        ("pos[a][b]", r"bad token 'pos\[a\]\[b\]'"),
    ],
)
def test_bad_instances_name_the_token(text, message):
    with pytest.raises(LawError, match=message):
        parse_law(text)


def test_the_registry_builds_an_instance_from_its_base_name():
    from dexter_drake.control.law.registry import PrimitiveRegistry

    built = []
    registry = PrimitiveRegistry({"pos": lambda robot, instance=None: built.append((robot, instance)),
                                  "rom": lambda robot: built.append((robot, "rom"))})
    registry.build("pos", "r")
    registry("pos[panda_hand_tcp]", "r")
    registry.build("rom", "r")
    assert built == [("r", None), ("r", "panda_hand_tcp"), ("r", "rom")]
    assert "pos[x]" in registry and "kc[x]" not in registry
    with pytest.raises(LawError, match=r"'rom\[x\]': 'rom' takes no instance"):
        registry.build("rom[x]", "r")
    with pytest.raises(LawError, match=r"controller 'kc\[x\]' cannot be built"):
        registry.build("kc[x]", "r")


def test_a_registered_primitive_can_be_named_in_a_law_and_a_law_file(tmp_path):
    """The vocabulary is open: registering a factory makes its name a controller a law may use."""
    from dexter_drake.control.law.file import load_law_file
    from dexter_drake.control.law.language import known_primitives
    from dexter_drake.control.law.registry import PrimitiveRegistry

    with pytest.raises(LawError, match="unknown controller 'wall_follow'"):
        parse_law("rom <| wall_follow")

    def wall_follow(robot, instance=None, *, gain=1.0):
        """φ_wall, keep a frame at a wall's distance."""
        return (robot, instance, gain)

    registry = PrimitiveRegistry()
    registry.register("wall_follow", wall_follow)
    law = parse_law("rom <| wall_follow[tcp](gain=3) <| pos")
    assert law.parameters_of("wall_follow[tcp]") == {"gain": 3.0}
    assert known_primitives()["wall_follow"] == "φ_wall, keep a frame at a wall's distance."
    path = tmp_path / "law.yaml"
    path.write_text("levels:\n- primitive: wall_follow\n  frame: tcp\n- primitive: rom\n")
    assert load_law_file(path).law().names == ("rom", "wall_follow[tcp]")
    for bad in ("Wall", "2d", "a-b", ""):
        with pytest.raises(LawError, match="bad controller name"):
            registry.register(bad, wall_follow)


class _Built:
    """Stands in for a primitive: what the registry sets on one."""

    damping = 1e-3
    weights = None
    task_rows = 3

    def __init__(self, **parameters):
        self.parameters = parameters

    def set_weights(self, weights):
        self.weights = tuple(weights)


def test_the_factory_declares_the_law_parameters_and_their_values_are_checked():
    from dexter_drake.control.law.registry import MAX_PARAMETER, PrimitiveRegistry

    def pos(robot, instance=None, *, gain=None, max_speed=None):
        return _Built(gain=gain, max_speed=max_speed)

    registry = PrimitiveRegistry({"pos": pos, "rom": lambda robot: _Built()})
    generic = ("weight", "damping", "lm_damping")
    assert registry.parameters("pos") == ("gain", "max_speed", *generic)
    assert registry.parameters("rom[x]") == generic
    built = registry.build("pos[tcp]", "r", parameters={"gain": 2.0, "damping": 0.5,
                                                        "weight": (1.0, 1.0, 2.0)})
    assert built.parameters == {"gain": 2.0, "max_speed": None}
    assert (built.damping, built.weights) == (0.5, (1.0, 1.0, 2.0))
    for parameters, message in (
            ({"gian": 3.0}, "unknown parameter 'gian' (pos takes: gain, max_speed, "
                 "weight, damping, lm_damping)"),
            ({"gain": 1e300}, f"parameter 'gain' must be one positive number ≤ {MAX_PARAMETER:g}"),
            ({"gain": float("nan")}, "parameter 'gain' must be one positive number"),
            ({"gain": 0.0}, "parameter 'gain' must be one positive number"),
            ({"gain": (1.0, 2.0)}, "parameter 'gain' must be one positive number"),
            ({"damping": -1.0}, "parameter 'damping' must be one number ≥ 0"),
            ({"weight": (1.0, -1.0, 1.0)}, "parameter 'weight' must be positive numbers"),
            ({"weight": (1.0, 1.0)}, "parameter 'weight' has 2 values for its 3 task rows")):
        with pytest.raises(LawError) as raised:
            registry.build("pos", "r", parameters=parameters)
        assert message in str(raised.value), (parameters, str(raised.value))
    with pytest.raises(LawError, match=r"unknown parameter .gain. \(rom takes: weight, damping, lm_"):
        registry.check_parameters("rom", {"gain": 1.0})


def test_hand_wired_primitives_get_unique_names_and_add_law_takes_a_law_string():
    """Two PositionControllers built without names go into one diagram (Drake needs unique
    names), and add_law parses a law string itself."""
    from pathlib import Path

    from pydrake.systems.framework import DiagramBuilder

    from dexter_drake.control import CommandedJoints, PointTarget, PositionController, add_law
    from dexter_drake.robots.loading import load_robot

    plant = load_robot(Path(__file__).parent / "data" / "mimic_gripper.urdf").plant
    joints = CommandedJoints.of(plant, ["shoulder_yaw", "shoulder_pitch", "elbow"])
    builder = DiagramBuilder()
    a, b = (builder.AddSystem(PositionController(plant, joints, [PointTarget(plant.GetFrameByName(f))]))
            for f in ("palm", "link2"))
    assert a.get_name() != b.get_name() and {a.get_name(), b.get_name()} <= {
        f"pos_{k}" for k in range(2, 1000)} | {"pos"}
    composer = add_law(builder, "pos[b] <| pos[a]", {"pos[a]": a, "pos[b]": b})
    assert composer.level_names == ["pos[a]", "pos[b]"]
    for primitive in (a, b):
        builder.ExportInput(primitive.GetInputPort("state"))
        builder.ExportInput(primitive.GetInputPort("reference"))
    builder.ExportOutput(composer.GetOutputPort("velocity"))
    builder.Build()  # no "Non-unique name"
    with pytest.raises(TypeError):
        PositionController(plant, joints, [PointTarget(plant.GetFrameByName("palm"))], 4.0)  # keyword-only


def test_the_library_raises_its_own_errors_under_the_package_root():
    """A bad input to a primitive is a ControlError: a DexterDrakeError and a ValueError."""
    from pathlib import Path

    from dexter_drake.control import CommandedJoints, ManipulabilityController
    from dexter_drake.control.errors import ControlError
    from dexter_drake.errors import DexterDrakeError
    from dexter_drake.robots.loading import load_robot

    plant = load_robot(Path(__file__).parent / "data" / "mimic_gripper.urdf").plant
    with pytest.raises(ControlError, match="nope") as raised:
        CommandedJoints.of(plant, ["shoulder_yaw", "nope"])
    assert isinstance(raised.value, DexterDrakeError) and isinstance(raised.value, ValueError)
    joints = CommandedJoints.of(plant, ["shoulder_yaw", "shoulder_pitch", "elbow"])
    with pytest.raises(ControlError, match="at least one frame"):
        ManipulabilityController(plant, joints, [])
    assert issubclass(LawError, ControlError)
