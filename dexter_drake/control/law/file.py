"""A control law in a YAML file: its levels with their frames, targets and parameters.

The file is read with `pydrake.common.yaml.yaml_load_typed` into the `LawFile` dataclass, so a
misspelled key or a value of the wrong type is refused. Levels are listed MOST SUPERIOR FIRST
(the priority order, as `Law.priority_order`; the law string reads the other way)::

    levels:
    - primitive: pos
      frame: panda_hand_tcp          # pos[panda_hand_tcp]
      target: [0.4, 0.2, 0.5]        # X, Y, Z (m, world); pose/orient: R, P, Y (rad) too
      parameters: {gain: 4, weight: [1, 1, 0.5]}
    - primitive: orient
      frame: panda_hand_tcp
      target: [3.14159, 0, 0]        # R, P, Y (rad): the frame's rotation in the world
    - primitive: kc
      parameters: {gain: 10}
    - primitive: rom

`frame` is the level's instance argument (``A/B`` for frame A in frame B); `target`, where given,
is the target of that frame's task, for a caller that takes targets from the file (the ``reach``
command). `parameters` holds any of the fields of `LawParameters`; which apply to which
primitive is up to the caller (``reach`` refuses one that does not apply).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the fields' types at run time.
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import List, Optional  # noqa: UP035 - the forms pydrake.common.yaml reads

from pydrake.common.yaml import yaml_load_typed

from dexter_drake.control.law.language import Law, LawError, split_instance


@dataclass
class LawParameters:
    """A level's parameters (None: the caller's default).

    Attributes:
        gain: The primitive's gain (φ_pos k_p, φ_orient k_r, φ_kc α, φ_rom), 1/s.
        max_speed: φ_pos/pose speed cap, m/s.
        max_rate: φ_orient turn-rate cap, rad/s.
        kr: pose: the orientation rows' gain, 1/s.
        length: pose: the orientation rows' scale to metres, m/rad.
        damping: The level's singularity-robust damping (relative).
        weight: Per-row weights within the level (empty: unweighted).
    """

    gain: Optional[float] = None  # noqa: UP045  # the primitive's gain (φ_pos k_p, φ_orient k_r, φ_kc α, φ_rom)
    max_speed: Optional[float] = None  # noqa: UP045  # m/s, φ_pos/pose speed cap
    max_rate: Optional[float] = None  # noqa: UP045  # rad/s, φ_orient turn-rate cap
    kr: Optional[float] = None  # noqa: UP045  # 1/s, pose: the orientation rows' gain
    length: Optional[float] = None  # noqa: UP045  # m/rad, pose: the orientation rows' scale to metres
    damping: Optional[float] = None  # noqa: UP045  # the level's singularity-robust damping (relative)
    weight: List[float] = field(default_factory=list)  # noqa: UP006 - per-row weights within the level

    def items(self) -> tuple:
        """The parameters given, as a `Law`'s (name, value) pairs.

        Returns:
            ((name, value), …) of the fields that are set, in field order; ``weight`` as a tuple.
        """
        out = []
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "weight":
                if value:
                    out.append((f.name, tuple(float(v) for v in value)))
            elif value is not None:
                out.append((f.name, float(value)))
        return tuple(out)


@dataclass
class LawLevel:
    """One level of a law file.

    Attributes:
        primitive: The primitive's name (a controller of the law vocabulary).
        frame: Its instance argument (a frame, or ``A/B``), optional.
        target: The frame's target, optional: X, Y, Z (m, world); pose/orient also R, P, Y (rad).
        parameters: The level's parameters.
    """

    primitive: str = ""
    frame: str = ""
    target: List[float] = field(default_factory=list)  # noqa: UP006
    parameters: LawParameters = field(default_factory=LawParameters)

    @property
    def key(self) -> str:
        """The level's key in a law string: ``primitive[frame]``, or ``primitive`` alone."""
        return f"{self.primitive}[{self.frame}]" if self.frame else self.primitive


@dataclass
class LawFile:
    """A law file's content.

    Attributes:
        levels: The levels, most superior first.
    """

    levels: List[LawLevel] = field(default_factory=list)  # noqa: UP006

    def law(self) -> Law:
        """The `Law` (most subordinate first, as a law string reads).

        Returns:
            The law, with each level's parameters.

        Raises:
            LawError: No level, a level without a primitive, or a bad primitive or frame.
        """
        if not self.levels:
            raise LawError("the law file lists no levels")
        for k, level in enumerate(self.levels):
            if not level.primitive:
                raise LawError(f"level {k + 1} of the law file has no primitive")
            if split_instance(level.key) != (level.primitive, level.frame or None):
                raise LawError(f"level {k + 1} of the law file: bad primitive or frame '{level.key}'")
        ordered = list(reversed(self.levels))
        return Law(tuple(level.key for level in ordered),
                   tuple(level.parameters.items() for level in ordered))

    def targets(self) -> list[tuple[str, str, list[float]]]:
        """(primitive, frame, target) of each level that gives a target.

        Returns:
            The targets, most superior level first.

        Raises:
            LawError: A target on a level without a frame.
        """
        found = []
        for level in self.levels:
            if level.target:
                if not level.frame:
                    raise LawError(f"law file: a target for '{level.primitive}' needs a frame")
                found.append((level.primitive, level.frame, [float(x) for x in level.target]))
        return found


class LawFileError(LawError):
    """A law file that cannot be read: missing, not YAML, or not a law."""


def load_law_file(path) -> LawFile:
    """Read a law file (module docstring).

    Args:
        path: The YAML file's path.

    Returns:
        The file's content, checked to be a law.

    Raises:
        LawFileError: One line, naming the file: it cannot be read, is not a regular UTF-8 text
            file of at most `MAX_TEXT_BYTES` (a FIFO, a device, a binary file), is empty, is not
            YAML of the schema (an unknown key, a value of the wrong type) or is not a law.
    """
    from dexter_drake.files import MAX_TEXT_BYTES, FileRefusedError, read_text

    path = Path(path)
    try:
        text = read_text(path, limit=MAX_TEXT_BYTES, what="law file")
    except FileRefusedError as e:  # a FIFO, a device, a binary file, more than a megabyte
        raise LawFileError(str(e)) from None
    except OSError as e:
        raise LawFileError(f"cannot read law file {path}: {e.strerror or e}") from None
    if not text.strip():
        raise LawFileError(f"law file {path.name} is empty")
    try:
        content = yaml_load_typed(schema=LawFile, data=text)
    except AssertionError:  # a list or a scalar where the schema has a mapping
        raise LawFileError(f"law file {path.name}: 'levels' must be a list of mappings "
                           "(primitive, frame, target, parameters)") from None
    except Exception as e:  # yaml's ParserError, RuntimeError (unknown key), ValueError (type)
        lines = [line.strip() for line in str(e).strip().splitlines() if line.strip()]
        message = "; ".join(lines[:3]) if lines else type(e).__name__
        raise LawFileError(f"law file {path.name}: {message}") from None
    try:
        content.law()
    except LawError as e:
        raise LawFileError(f"law file {path.name}: {e}") from None
    return content
