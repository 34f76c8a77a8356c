"""Control laws: primitives composed with the paper's "subject-to" operator ◁ (Sec. IV).

A law is written as in the paper, most subordinate first, the rightmost most superior:

    R1 = parse_law("rom <| kc <| pos <| obs")        # φ_rom ◁ φ_kc ◁ φ_pos ◁ φ_obs (Eq. 9)
    R2 = parse_law("rom <| kc <| obs")               # Eq. 10
    R3 = parse_law("rom <| kc <| vc <| obs")         # Eq. 11
    CG = R2 << parse_law("wc")                       # φ_cg = φ_R2 ◁ φ_wc (Eq. 12)

``a << b`` is the Python spelling of a ◁ b ("a subject to b"); it is left-associative, so
``a << b << c`` = (a ◁ b) ◁ c puts c above b above a — strict priority in reading order.
``◁`` itself is accepted in strings too.

A controller may be named as an instance, ``name[ARG]``: the primitive `name` acting on ARG (the
frame it drives or measures, e.g. ``pos[panda_hand_tcp]``), so one primitive can appear any
number of times with different arguments:

    parse_law("rom <| kc <| orient[panda_hand_tcp] <| pos[panda_hand_tcp]")

A plain name and each ``name[ARG]`` are distinct levels; the same key twice is refused.
`Law.names` keeps the keys as written; `split_instance` splits one into (name, ARG). A relative
task names two frames, ``pos[A/B]``: frame A's position in frame B (`PointTarget.relative_to`).

A level may carry parameters after its key, in parentheses, as keyword arguments: a number, or a
list of numbers in brackets::

    parse_law("rom <| kc(gain=10) <| pos[left_gripper](gain=2, weight=[1, 1, 0.5])")

`Law.parameters` keeps them, per level, as written (names are not checked here: what a name means
is up to whoever builds the primitives, e.g. the ``reach`` command). Errors name the bad token.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from dexter_drake.control.errors import ControlError

# The primitive names a law may use, and what they are (Sec. V).
PRIMITIVE_NAMES = {
    "kc": "φ_kc, kinematic conditioning (ascend κ_m)",
    "vc": "φ_vc, visual conditioning (ascend the MoL)",
    "rom": "φ_rom, range of motion (descend c_rom)",
    "obs": "φ_obs, self-collision and table avoidance",
    "pos": "φ_pos, operational-space position control",
    "wc": "φ_wc, wrench-closure grasp control",
    "track": "φ_track, gaze: the head keeps the inspected feature in view (not in the paper)",
    "orient": "φ_orient, hold a held object's orientation (not in the paper)",
    "pose": "φ_pos with orientation: a frame's position and orientation in one level (6 rows)",
}

# The names a law may use: the built-in ones, and those declared since (`declare_primitive`).
_VOCABULARY: dict[str, str] = dict(PRIMITIVE_NAMES)

_OPERATOR = re.compile(r"\s*(?:<\||◁)\s*")
_TOKEN = re.compile(r"[a-z][a-z0-9_]*")
# name[ARG]: ARG is anything a frame may be called, except brackets, whitespace and the operator.
_INSTANCE = re.compile(r"(?P<name>[a-z][a-z0-9_]*)\[(?P<arg>[^\[\]\s<|◁()]+)\]")
# A level: its key, then optional parameters in parentheses.
_LEVEL = re.compile(r"(?P<key>[^()\s]+)\s*(?:\((?P<parameters>[^()]*)\))?")
_PARAMETER_NAME = re.compile(r"[a-z_][a-z0-9_]*")
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")

ParameterValue = float | tuple[float, ...]


class LawError(ControlError):
    """A malformed control-law string or an unknown controller name."""


def split_instance(key: str) -> tuple[str, str | None]:
    """A law's controller key as (primitive name, instance argument or None).

    "pos[panda_hand_tcp]" → ("pos", "panda_hand_tcp"), "pos" → ("pos", None).

    Args:
        key: A controller key as a law writes it.

    Returns:
        (name, argument); the key itself and None where it is not an instance.
    """
    match = _INSTANCE.fullmatch(key)
    if match:
        return match["name"], match["arg"]
    return key, None


def _parameter_value(text: str, where: str) -> ParameterValue:
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        items = [t.strip() for t in text[1:-1].split(",")]
        if not all(_NUMBER.fullmatch(t) for t in items):
            raise LawError(f"{where}: '{text}' is not a list of numbers")
        return tuple(float(t) for t in items)
    if not _NUMBER.fullmatch(text):
        raise LawError(f"{where}: '{text}' is not a number or a list of numbers [a, b, …]")
    return float(text)


def parse_parameters(text: str, key: str) -> tuple[tuple[str, ParameterValue], ...]:
    """"gain=2, weight=[1, 1, 0.5]" → (("gain", 2.0), ("weight", (1.0, 1.0, 0.5))).

    Args:
        text: The text between a level's parentheses.
        key: The level's key, for the errors.

    Returns:
        The (name, value) pairs in the order written; empty for an empty text.

    Raises:
        LawError: Naming the bad parameter and the level `key`: unbalanced brackets, a part that is
            not name=value, a name given twice, or a value that is not a number or a list of numbers.
    """
    parts, depth, start = [], 0, 0
    for i, c in enumerate(text):
        depth += (c == "[") - (c == "]")
        if depth < 0 or depth > 1:
            raise LawError(f"malformed parameters of '{key}': unbalanced brackets in '({text})'")
        if c == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    if depth:
        raise LawError(f"malformed parameters of '{key}': unbalanced brackets in '({text})'")
    parts.append(text[start:])
    if len(parts) == 1 and not parts[0].strip():
        return ()
    parameters = []
    for part in parts:
        name, sep, value = part.partition("=")
        name = name.strip()
        if not sep or not _PARAMETER_NAME.fullmatch(name):
            raise LawError(f"malformed parameters of '{key}': bad parameter '{part.strip()}' "
                           f"(write name=value)")
        if name in [n for n, _ in parameters]:
            raise LawError(f"parameter '{name}' of '{key}' given twice")
        parameters.append((name, _parameter_value(value, f"parameter '{name}' of '{key}'")))
    return tuple(parameters)


def _format_value(value: ParameterValue) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{v:g}" if float(f"{v:g}") == v else repr(v) for v in value) + "]"
    return f"{value:g}" if float(f"{value:g}") == value else repr(value)


@dataclass(frozen=True)
class Law:
    """A control law: controller keys as written ("pos", "pos[panda_hand_tcp]"), most subordinate
    first.

    Attributes:
        names: The controller keys, most subordinate first.
        parameters: Each level's (name, value) pairs, as written (empty where it has none; may be
            left out altogether).

    Raises:
        LawError: No controller, a parameter set per level missing, an unknown controller, or a key
            repeated.
    """

    names: tuple[str, ...]
    parameters: tuple[tuple[tuple[str, ParameterValue], ...], ...] = ()

    def __post_init__(self):
        if not self.parameters:
            object.__setattr__(self, "parameters", tuple(() for _ in self.names))
        if len(self.parameters) != len(self.names):
            raise LawError(f"{len(self.parameters)} parameter sets for {len(self.names)} controllers")
        if not self.names:
            raise LawError("a control law needs at least one controller")
        for key in self.names:
            name, _ = split_instance(key)
            if name not in _VOCABULARY:
                where = "" if name == key else f" in '{key}'"
                raise LawError(f"unknown controller '{name}'{where} "
                               f"(known: {', '.join(_VOCABULARY)})")
        if len(set(self.names)) != len(self.names):
            repeated = sorted({k for k in self.names if self.names.count(k) > 1})
            raise LawError(f"controller repeated in law '{self}': {', '.join(repeated)}")

    @property
    def primitives(self) -> tuple[str, ...]:
        """The primitive name of each level, most subordinate first ("pos[a]" → "pos")."""
        return tuple(split_instance(k)[0] for k in self.names)

    def parameters_of(self, key: str) -> dict[str, ParameterValue]:
        """The parameters of the level `key` ("pos[F]").

        Args:
            key: One of `names`.

        Returns:
            A dict name → value (empty if none).

        Raises:
            ValueError: `key` is not a level of this law.
        """
        return dict(self.parameters[self.names.index(key)])

    def __lshift__(self, superior: Law) -> Law:
        """self ◁ superior: `superior` runs above every level of `self`."""
        return Law(self.names + superior.names, self.parameters + superior.parameters)

    @property
    def priority_order(self) -> tuple[str, ...]:
        """The names most superior first — the composer's level order."""
        return tuple(reversed(self.names))

    def __str__(self) -> str:
        return " <| ".join(
            key + ("(" + ", ".join(f"{n}={_format_value(v)}" for n, v in parameters) + ")"
                   if parameters else "")
            for key, parameters in zip(self.names, self.parameters, strict=True))


def declare_primitive(name: str, description: str = "") -> None:
    """Make `name` a controller that laws parsed from now on may use (an open vocabulary).

    `PrimitiveRegistry` declares the name of every factory it is given, so a primitive a user
    registers can be named in a law string and a law file. Declaring a built-in name again keeps
    its description (the first non-empty description given stays).

    Args:
        name: the controller's name as a law writes it: a lowercase letter, then lowercase
            letters, digits or ``_`` (e.g. ``"reach_wall"``).
        description: one line saying what the controller does (listed by `known_primitives`).

    Raises:
        LawError: `name` is not a valid controller name.
    """
    if not isinstance(name, str) or not _TOKEN.fullmatch(name):
        raise LawError(f"bad controller name {name!r}: a lowercase letter, then lowercase letters, "
                       f"digits or '_'")
    if not _VOCABULARY.get(name):
        _VOCABULARY[name] = description


def known_primitives() -> dict[str, str]:
    """The controller names a law may use now, each with its description (built-in first).

    Returns:
        A new dict name → description.
    """
    return dict(_VOCABULARY)


def parse_law(text: str) -> Law:
    """Parse ``"rom <| kc <| pos <| obs"`` into a Law.

    Also with ◁, with instances ``"pos[FRAME]"``, with parameters ``"pos[FRAME](gain=2)"``.

    Args:
        text: The law string, most subordinate first.

    Returns:
        The law.

    Raises:
        LawError: Naming the bad token: an empty law, a missing controller around ``<|``, a bad
            token, bad parameters or an unknown or repeated controller.
    """
    if not isinstance(text, str) or not text.strip():
        raise LawError("empty control law")
    tokens = _OPERATOR.split(text.strip())
    keys, parameters = [], []
    for token in tokens:
        if not token:
            raise LawError(f"malformed control law '{text}': missing controller around '<|'")
        level = _LEVEL.fullmatch(token)
        key = level["key"] if level else token
        if not level or not (_TOKEN.fullmatch(key) or _INSTANCE.fullmatch(key)):
            raise LawError(f"malformed control law '{text}': bad token '{token}'")
        keys.append(key)
        parameters.append(() if level["parameters"] is None
                          else parse_parameters(level["parameters"], key))
    return Law(tuple(keys), tuple(parameters))


R1 = parse_law("rom <| kc <| pos <| obs")
R2 = parse_law("rom <| kc <| obs")
R3 = parse_law("rom <| kc <| vc <| obs")
CG = R2 << parse_law("wc")
LAWS = {"R1": R1, "R2": R2, "R3": R3, "cg": CG, "R3wc": R3 << parse_law("wc")}
