"""The API reference stays complete: every public class, method and function of the control library
(dexter_drake/control) has a Google-style docstring that names each of
its arguments under ``Args:`` and, where it returns a value, has ``Returns:``; every dataclass
names its fields under ``Attributes:``; every system's
``.. pydrake_system::`` ports are typed under ``Ports:``. Read from the source (ast), not imported."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ROOT / "dexter_drake" / "control"
NOT_YET: tuple[str, ...] = ()  # sub-folders not yet held to it (none)
SECTION = re.compile(r"^(\w[\w ]*):\s*$")


def library_modules() -> list[Path]:
    return [path for path in sorted(LIBRARY.rglob("*.py"))
            if path.relative_to(LIBRARY).parts[0] not in NOT_YET
            and not any(part.startswith("_") and part != "__init__.py"
                        for part in path.relative_to(LIBRARY).parts)]


def sections(docstring: str) -> dict[str, list[str]]:
    """Google-style sections of a (cleaned) docstring: title → its indented lines."""
    found: dict[str, list[str]] = {}
    current = None
    for line in docstring.splitlines():
        match = SECTION.match(line)
        if match:
            current = found.setdefault(match[1], [])
        elif current is not None and (line.startswith(" ") or not line.strip()):
            current.append(line)
        else:
            current = None
    return found


def documented_arguments(docstring: str) -> set[str]:
    return {match[1].lstrip("*") for line in sections(docstring).get("Args", [])
            if (match := re.match(r"^    (\*{0,2}\w+)( \(.*?\))?:", line))}


def arguments(function: ast.FunctionDef) -> list[str]:
    a = function.args
    names = [x.arg for x in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
    names += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
    return [n for n in names if n not in ("self", "cls")]


def returns_a_value(function: ast.FunctionDef) -> bool:
    def walk(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                continue
            if isinstance(child, ast.Return) and child.value is not None and not (
                    isinstance(child.value, ast.Constant) and child.value.value is None):
                return True
            if walk(child):
                return True
        return False
    return walk(function)


def is_property(function: ast.FunctionDef) -> bool:
    return any((isinstance(d, ast.Name) and d.id in ("property", "cached_property"))
               or (isinstance(d, ast.Attribute) and d.attr in ("setter", "getter"))
               for d in function.decorator_list)


def definitions():
    """(where, kind, node, docstring): each public function, class, method and constructor."""
    for path in library_modules():
        module = ast.parse(path.read_text())
        where = path.relative_to(ROOT)
        for node in module.body:
            if not isinstance(node, (ast.FunctionDef, ast.ClassDef)) or node.name.startswith("_"):
                continue
            if isinstance(node, ast.FunctionDef):
                yield f"{where}:{node.name}", "function", node, ast.get_docstring(node) or ""
            elif isinstance(node, ast.ClassDef):
                class_doc = ast.get_docstring(node) or ""
                yield f"{where}:{node.name}", "class", node, class_doc
                for member in node.body:
                    if not isinstance(member, ast.FunctionDef):
                        continue
                    name = f"{where}:{node.name}.{member.name}"
                    if member.name == "__init__":  # rendered merged into the class
                        yield name, "constructor", member, class_doc
                    elif not member.name.startswith("_"):
                        kind = "property" if is_property(member) else "method"
                        yield name, kind, member, ast.get_docstring(member) or ""


def is_dataclass(node: ast.ClassDef) -> bool:
    return any((isinstance(d, ast.Name) and d.id == "dataclass")
               or (isinstance(d, ast.Call) and getattr(d.func, "id", None) == "dataclass")
               for d in node.decorator_list)


def documented_attributes(docstring: str) -> set[str]:
    return {match[1] for line in sections(docstring).get("Attributes", [])
            if (match := re.match(r"^    (\w+)( \(.*?\))?:", line))}


def problems(where, kind, node, docstring) -> list[str]:
    if not docstring:
        return [f"{where}: no docstring"]
    if kind == "class" and is_dataclass(node):  # a config's fields are its constructor's arguments
        fields = [f.target.id for f in node.body
                  if isinstance(f, ast.AnnAssign) and isinstance(f.target, ast.Name)]
        missing = [f for f in fields if f not in documented_attributes(docstring)]
        return [f"{where}: Attributes: does not name {', '.join(missing)}"] if missing else []
    if kind in ("class", "property"):
        return []
    found = []
    names = arguments(node)
    if names:
        missing = [n for n in names if n not in documented_arguments(docstring)]
        if "Args" not in sections(docstring):
            found.append(f"{where}: takes {', '.join(names)} but has no Args:")
        elif missing:
            found.append(f"{where}: Args: does not name {', '.join(missing)}")
    if kind != "constructor" and returns_a_value(node) and not (
            {"Returns", "Yields"} & set(sections(docstring))):
        found.append(f"{where}: returns a value but has no Returns:")
    return found


def test_the_checker_catches_what_it_must():
    bare = ast.parse("def f(x, *, y=1):\n    '''Summary.'''\n    return x + y\n").body[0]
    assert problems("f", "function", bare, ast.get_docstring(bare)) == [
        "f: takes x, y but has no Args:", "f: returns a value but has no Returns:"]
    half = ast.parse("def f(x, y):\n    '''S.\n\n    Args:\n        x: An x.\n    '''\n").body[0]
    assert problems("f", "function", half, ast.get_docstring(half)) == ["f: Args: does not name y"]
    whole = ast.parse("def f(x, **kw):\n    '''S.\n\n    Args:\n        x (float): An x,\n"
                      "            on two lines.\n        **kw: More.\n\n    Returns:\n        x.\n    '''\n"
                      "    def g():\n        return 1\n    return x\n").body[0]
    assert problems("f", "function", whole, ast.get_docstring(whole)) == []
    nested_only = ast.parse("def f():\n    '''S.'''\n    def g():\n        return 1\n").body[0]
    assert problems("f", "function", nested_only, ast.get_docstring(nested_only)) == []
    config = ast.parse("@dataclass(frozen=True)\nclass C:\n    '''S.\n\n    Attributes:\n"
                       "        a: An a.\n    '''\n\n    a: float = 1.0\n    b: int = 2\n").body[0]
    assert problems("C", "class", config, ast.get_docstring(config)) == ["C: Attributes: does not name b"]


def test_the_library_has_modules_to_check():
    assert len(library_modules()) >= 20
    assert sum(1 for _ in definitions()) >= 150


@pytest.mark.parametrize("folder", ["fields", "primitives", "limits", "law", "drivers"])
def test_every_public_definition_documents_its_arguments_and_result(folder):
    found = [p for where, kind, node, doc in definitions() if f"control/{folder}/" in where
             for p in problems(where, kind, node, doc)]
    assert not found, "\n".join(found)


def system_ports(docstring: str) -> list[str]:
    """The port names of a docstring's ``.. pydrake_system::`` block."""
    block = docstring.split(".. pydrake_system::", 1)[1]
    return re.findall(r"^\s+- ([\w]+)\s*$", block.split("\n\n", 2)[1], re.M)


def test_every_system_types_its_ports():
    found = []
    for where, kind, _, doc in definitions():
        if kind != "class" or ".. pydrake_system::" not in doc:
            continue
        ports = "\n".join(sections(doc).get("Ports", []))
        if not ports:
            found.append(f"{where}: no Ports: section")
        for port in system_ports(doc):
            if not re.search(rf"``{port}`` \((input|output)\): (vector|abstract)", ports):
                found.append(f"{where}: port '{port}' has no '``{port}`` (input|output): vector|abstract'")
    assert not found, "\n".join(found)
