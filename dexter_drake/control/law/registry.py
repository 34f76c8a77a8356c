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

A registry is callable as ``registry(name, *args)``, the `make_primitive(name, station)` that
`dexter.controlled_station.build_controlled_station` takes.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping

from dexter_drake.control.law.language import LawError, split_instance
from dexter_drake.control.primitives.primitive import Primitive

PrimitiveFactory = Callable[..., Primitive]


class PrimitiveRegistry:
    """Factories by controller name; `build` raises LawError for a name it has no factory for."""

    def __init__(self, factories: Mapping[str, PrimitiveFactory] | None = None):
        self._factories: dict[str, PrimitiveFactory] = dict(factories or {})

    def register(self, name: str, factory: PrimitiveFactory) -> None:
        """Build `name` with `factory` from now on (replacing any factory it had)."""
        self._factories[name] = factory

    def extended(self, **factories: PrimitiveFactory) -> PrimitiveRegistry:
        """A new registry: these factories added to (or replacing) this one's; this one unchanged."""
        return PrimitiveRegistry({**self._factories, **factories})

    def names(self) -> tuple[str, ...]:
        return tuple(self._factories)

    def __contains__(self, name: str) -> bool:
        """Whether `name` (a plain name, or an instance key "name[ARG]") has a factory."""
        return split_instance(name)[0] in self._factories

    def build(self, name: str, *args, **kwargs) -> Primitive:
        """The primitive `name`, built by its factory from `args`; for an instance key
        "base[ARG]", `base`'s factory called with ``instance=ARG`` as well."""
        base, argument = split_instance(name)
        if base not in self._factories:
            raise LawError(f"controller '{name}' cannot be built here (available: "
                           f"{', '.join(self._factories) or 'none'})")
        factory = self._factories[base]
        if argument is None:
            return factory(*args, **kwargs)
        if not _takes_instance(factory):
            raise LawError(f"controller '{name}': '{base}' takes no instance argument here "
                           f"(write '{base}')")
        return factory(*args, instance=argument, **kwargs)

    __call__ = build


def _takes_instance(factory: PrimitiveFactory) -> bool:
    try:
        parameters = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):  # a builtin without a signature: let the call decide
        return True
    return any(p.name == "instance" or p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters)
