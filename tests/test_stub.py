"""The type stub of the compiled module names what the module has: every
public function and class, and every public attribute of each class."""

from __future__ import annotations

import ast
from pathlib import Path

import meltburn
from meltburn import _core

STUB = Path(meltburn.__file__).with_name("_core.pyi")


def _stubbed() -> dict[str, set[str] | None]:
    """Top-level names of the stub; for classes, the names they define."""
    names: dict[str, set[str] | None] = {}
    for node in ast.parse(STUB.read_text()).body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
            names[node.name] = members
        elif isinstance(node, ast.FunctionDef):
            names[node.name] = None
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = None
    return names


def test_the_stub_names_every_function_class_and_attribute_of_the_module():
    stubbed = _stubbed()
    missing = []
    for name in dir(_core):
        if name.startswith("_") and name != "__version__":
            continue
        if name not in stubbed:
            missing.append(name)
            continue
        value = getattr(_core, name)
        members = stubbed[name]
        if isinstance(value, type) and members is not None:
            for attribute in dir(value):
                if attribute.startswith("_") or attribute in members:
                    continue
                if isinstance(value, type) and issubclass(value, BaseException):
                    continue
                missing.append(f"{name}.{attribute}")
    assert not missing, f"missing from _core.pyi: {missing}"
