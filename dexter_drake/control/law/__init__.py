"""Control laws written as in the paper (``"rom <| kc <| pos <| obs"``): the language, law files,
the registry of primitive factories, and the wiring of a law into a diagram.
"""

from dexter_drake.control.law.file import (
    LawFile,
    LawFileError,
    LawLevel,
    LawParameters,
    load_law_file,
)
from dexter_drake.control.law.language import (
    _INSTANCE,
    _LEVEL,
    _NUMBER,
    _OPERATOR,
    _PARAMETER_NAME,
    _TOKEN,
    CG,
    LAWS,
    PRIMITIVE_NAMES,
    R1,
    R2,
    R3,
    Law,
    LawError,
    parse_law,
    parse_parameters,
    split_instance,
)
from dexter_drake.control.law.registry import (
    PrimitiveRegistry,
)
from dexter_drake.control.law.wiring import (
    add_law,
    add_qp_law,
    connect_primitive,
)

__all__ = [
    "CG",
    "LAWS",
    "Law",
    "LawError",
    "LawFile",
    "LawFileError",
    "LawLevel",
    "LawParameters",
    "PRIMITIVE_NAMES",
    "PrimitiveRegistry",
    "R1",
    "R2",
    "R3",
    "_INSTANCE",
    "_LEVEL",
    "_NUMBER",
    "_OPERATOR",
    "_PARAMETER_NAME",
    "_TOKEN",
    "add_law",
    "add_qp_law",
    "connect_primitive",
    "load_law_file",
    "parse_law",
    "parse_parameters",
    "split_instance",
]
