"""Where a law's names become primitives: one registry of factories, by name.

A law string names its controllers ("rom <| kc <| pos"); a `PrimitiveRegistry` says how each name
is built for a given robot and experiment. Factories take whatever the caller builds with (a
station, or a plant and its joints) and return a `Primitive`::

    registry = PrimitiveRegistry({"kc": lambda station: ..., "pos": lambda station: ...})
    kc = registry.build("kc", station)
    inspection = registry.extended(vc=lambda station: ...)   # a copy with more, or other, factories

An instance key from a law, ``name[ARG]`` (e.g. "pos[panda_hand_tcp]"), is built by `name`'s
factory with the bracket's text as the keyword argument ``instance``::

    registry.build("pos[panda_hand_tcp]", station)   # = factory_pos(station, instance="panda_hand_tcp")

A factory that takes no ``instance`` keyword (nor ``**kwargs``) cannot be instanced; building
``name[ARG]`` with it raises LawError naming the key.

A factory declares the parameters a law may give its primitive as keyword-only arguments::

    def make_kc(station, *, gain=None): ...                  # "kc(gain=20)" → make_kc(station, gain=20.0)

and every primitive also takes ``weight`` (per-row weights, `Primitive.set_weights`), ``damping``
and ``lm_damping`` (`Primitive.damping`), applied after it is built. `build` refuses a parameter
the factory does not declare, naming those it does, and a value out of range
(`check_parameters`) before it builds anything. Registering a factory declares its name in the law
vocabulary (`declare_primitive`), so a user's own primitive can be named in a law string and a law
file.

A registry is callable as ``registry(name, *args)``, the `make_primitive(name, station)` that
`dexter.controlled_station.build_controlled_station` takes.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping

from dexter_drake.control.law.language import LawError, ParameterValue, declare_primitive, split_instance
from dexter_drake.control.primitives.primitive import Primitive

PrimitiveFactory = Callable[..., Primitive]

# Parameters every primitive takes, whatever its factory declares.
GENERIC_PARAMETERS = ("weight", "damping", "lm_damping")
# The largest value a law parameter may have: beyond it a gain overflows a rate (1e300·e is inf).
MAX_PARAMETER = 1e6


class PrimitiveRegistry:
    """Factories by controller name, each declaring the law parameters it takes.

    Args:
        factories: name → factory; each name is declared in the law vocabulary
            (`declare_primitive`), with the first line of the factory's docstring as its
            description.
    """

    def __init__(self, factories: Mapping[str, PrimitiveFactory] | None = None):
        self._factories: dict[str, PrimitiveFactory] = {}
        for name, factory in (factories or {}).items():
            self.register(name, factory)

    def register(self, name: str, factory: PrimitiveFactory, description: str = "") -> None:
        """Build `name` with `factory` from now on (replacing any factory it had).

        Args:
            name: the controller's name in a law.
            factory: called as ``factory(*args, [instance=ARG,] **parameters)``; its keyword-only
                arguments are the law parameters it takes.
            description: one line for the vocabulary (default: the factory's docstring's first).

        Raises:
            LawError: `name` is not a valid controller name.
        """
        declare_primitive(name, description or _first_line(factory))
        self._factories[name] = factory

    def extended(self, **factories: PrimitiveFactory) -> PrimitiveRegistry:
        """A new registry: these factories added to (or replacing) this one's; this one unchanged.

        Args:
            **factories: name → factory.

        Returns:
            The new registry.

        Raises:
            LawError: A name that is not a valid controller name.
        """
        return PrimitiveRegistry({**self._factories, **factories})

    def names(self) -> tuple[str, ...]:
        """The names this registry builds, in registration order.

        Returns:
            The names.
        """
        return tuple(self._factories)

    def __contains__(self, name: str) -> bool:
        """Whether `name` (a plain name, or an instance key "name[ARG]") has a factory."""
        return split_instance(name)[0] in self._factories

    def parameters(self, name: str) -> tuple[str, ...]:
        """The law parameters `name` takes: its factory's keyword-only arguments, then
        `GENERIC_PARAMETERS`.

        Args:
            name: A controller name or an instance key "name[ARG]".

        Returns:
            The parameters' names.

        Raises:
            LawError: No factory for `name`.
        """
        return (*_declared(self._factory(name)), *GENERIC_PARAMETERS)

    def check_parameters(self, name: str, parameters: Mapping[str, ParameterValue]) -> None:
        """Refuse, before anything is built, a parameter `name` does not take or a bad value.

        A declared parameter is one number in (0, `MAX_PARAMETER`] (a list of them where the
        factory's default is a tuple); ``damping`` and ``lm_damping`` one number in
        [0, `MAX_PARAMETER`];
        ``weight`` one number or a list, each in (0, `MAX_PARAMETER`].

        Args:
            name: A controller name or an instance key "name[ARG]".
            parameters: The law's parameters of this level.

        Raises:
            LawError: No factory for `name`, or naming the parameter and what it must be.
        """
        factory = self._factory(name)
        base = split_instance(name)[0]
        declared = _declared(factory)
        for key, value in parameters.items():
            if key not in declared and key not in GENERIC_PARAMETERS:
                raise LawError(f"unknown parameter '{key}' ({base} takes: "
                               f"{', '.join([*declared, *GENERIC_PARAMETERS])})")
            values = value if isinstance(value, tuple) else (value,)
            lists = key == "weight" or isinstance(declared.get(key), tuple)
            lowest = 0.0 if key in ("damping", "lm_damping") else None
            if (isinstance(value, tuple) and not lists) or not all(
                    math.isfinite(v) and v <= MAX_PARAMETER and (v >= 0.0 if lowest == 0.0 else v > 0.0)
                    for v in values):
                what = ("one number ≥ 0" if lowest == 0.0 else
                        "positive numbers" if lists else "one positive number")
                raise LawError(f"parameter '{key}' must be {what} ≤ {MAX_PARAMETER:g}, got "
                               f"{list(value) if isinstance(value, tuple) else value}")

    def build(self, name: str, *args: object, parameters: Mapping[str, ParameterValue] | None = None,
              **kwargs: object) -> Primitive:
        """The primitive `name`, built by its factory from `args`.

        Args:
            name: a controller name, or an instance key "base[ARG]" (then `base`'s factory is
                called with ``instance=ARG`` as well).
            *args: what the factories build from (a station, or a robot and its joints).
            parameters: the law's parameters of this level (`Law.parameters_of`): the declared
                ones are passed to the factory, ``weight`` and ``damping`` set on the result.
            **kwargs: passed to the factory as they are.

        Returns:
            The primitive (not yet added to a diagram).

        Raises:
            LawError: no factory for `name`; an instance of a factory that takes none; a
                parameter it does not take, or a bad value (`check_parameters`).
        """
        parameters = dict(parameters or {})
        self.check_parameters(name, parameters)
        base, argument = split_instance(name)
        factory = self._factory(name)
        declared = {k: v for k, v in parameters.items() if k not in GENERIC_PARAMETERS}
        if argument is not None:
            if not _takes_instance(factory):
                raise LawError(f"controller '{name}': '{base}' takes no instance argument here "
                               f"(write '{base}')")
            kwargs["instance"] = argument
        primitive = factory(*args, **declared, **kwargs)
        return _with_generic(primitive, parameters)

    __call__ = build

    def _factory(self, name: str) -> PrimitiveFactory:
        base = split_instance(name)[0]
        if base not in self._factories:
            raise LawError(f"controller '{name}' cannot be built here (available: "
                           f"{', '.join(self._factories) or 'none'})")
        return self._factories[base]


def _with_generic(primitive: Primitive, parameters: Mapping[str, ParameterValue]) -> Primitive:
    """`primitive` with the law's ``damping`` and ``weight`` applied."""
    for key in ("damping", "lm_damping"):  # the level's dampings (`Primitive.damping`)
        if key in parameters:
            setattr(primitive, key, float(parameters[key]))
    if "weight" in parameters:
        weight = parameters["weight"]
        weight = weight if isinstance(weight, tuple) else (weight,)
        rows = primitive.task_rows
        if rows is not None and len(weight) != rows:
            raise LawError(f"parameter 'weight' has {len(weight)} values for its {rows} task rows")
        primitive.set_weights(weight)
    return primitive


def _declared(factory: PrimitiveFactory) -> dict[str, object]:
    """The factory's keyword-only arguments (but ``instance``), with their defaults."""
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin without a signature: it declares nothing
        return {}
    return {p.name: p.default for p in signature.parameters.values()
            if p.kind is inspect.Parameter.KEYWORD_ONLY and p.name != "instance"}


def _first_line(factory: PrimitiveFactory) -> str:
    doc = inspect.getdoc(factory) or ""
    return doc.splitlines()[0] if doc else ""


def _takes_instance(factory: PrimitiveFactory) -> bool:
    try:
        parameters = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):  # a builtin without a signature: let the call decide
        return True
    return any(p.name == "instance" or p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters)
