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
