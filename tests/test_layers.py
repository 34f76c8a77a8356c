"""The package's folders are its layers: each imports only the layers below it, never in a cycle."""

from __future__ import annotations

import ast
from pathlib import Path

import dexter_drake

PACKAGE = Path(dexter_drake.__file__).parent

# Lowest first. A module may import its own layer's modules (but an experiment never imports
# another experiment) and any layer below its own.
LAYERS = [
    {"dexter_drake", "dexter_drake.cache", "dexter_drake.errors", "dexter_drake.files",
     "dexter_drake.plain_data"},
    {"dexter_drake.control", "dexter_drake.perception", "dexter_drake.estimation"},
    {"dexter_drake.robots"},
    {"dexter_drake.control.loop"},  # the closed loop on any robot: loads models
    {"dexter_drake.dexter"},
    {"dexter_drake.phases", "dexter_drake.batch"},
    {"dexter_drake.experiments"},
    {"dexter_drake.app"},
]


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> int:
    best, depth = None, -1
    for k, layer in enumerate(LAYERS):
        for prefix in layer:
            if (module == prefix or module.startswith(prefix + ".")) and prefix.count(".") > depth:
                best, depth = k, prefix.count(".")
    assert best is not None, module
    return best


def imports_of(path: Path) -> set[str]:
    """Every dexter_drake module `path` imports, at module level or inside a function."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("dexter_drake")}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module.startswith("dexter_drake"):
            found.add(node.module)
    return found


def graph() -> dict[str, set[str]]:
    return {module_name(p): imports_of(p) for p in sorted(PACKAGE.rglob("*.py"))}


def test_every_module_imports_only_its_layer_and_below():
    wrong = []
    for module, imported in graph().items():
        for other in imported:
            if layer_of(other) > layer_of(module):
                wrong.append(f"{module} imports {other}")
            elif other != module and all(m.startswith("dexter_drake.experiments.") for m in (module, other)):
                wrong.append(f"experiment {module} imports experiment {other}")
    assert not wrong, "\n".join(sorted(wrong))


def test_no_import_cycles():
    edges = graph()
    modules = set(edges)

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    adjacency = {m: {r for r in map(resolve, edges[m]) if r and r != m} for m in modules}
    state: dict[str, int] = {}
    cycles = []

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for n in sorted(adjacency[m]):
            if state.get(n) == 1:
                cycles.append(" -> ".join(stack[stack.index(n):] + [m, n]) if n in stack else f"{m} -> {n}")
            elif n not in state:
                visit(n, stack + [m])
        state[m] = 2

    for m in sorted(modules):
        if m not in state:
            visit(m, [])
    assert not cycles, "\n".join(cycles)


def test_every_package_lists_its_public_names():
    """Each package has `__all__`, and every name in it is importable from the package."""
    import importlib

    for init in sorted(PACKAGE.rglob("__init__.py")):
        name = module_name(init)
        package = importlib.import_module(name)
        if name == "dexter_drake":
            continue
        assert hasattr(package, "__all__"), name
        for public in package.__all__:
            found = hasattr(package, public) or importlib.util.find_spec(f"{name}.{public}")
            assert found, f"{name}.{public}"
