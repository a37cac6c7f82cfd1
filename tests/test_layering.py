"""The package's layers import only downwards: no cycle, nothing hidden in a lazy import.

Every ``from encircle.X import …`` / ``from ..X import …`` in ``src/encircle`` — at
module level or inside a function, where cycles like to hide — must go to a module of a
lower layer than the importing one (or stay inside its own package). A new top-level
module must be given a layer here.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "encircle"

#: Top-level modules and packages of encircle, bottom first.
LAYERS = [
    {"errors", "text", "names", "lazy", "compiling", "strict_yaml"},
    {"settings", "outputs", "geometry", "dynamics", "reading"},
    {"core", "cells", "metrics", "recipes"},
    {"world"},
    {"control", "strategies"},
    {"sim"},
    {"batch"},
    {"viz"},
    {"experiments", "envs", "ros", "policy_files"},
    {"learned"},
    {"commands"},
    {"cli"},
    {"__init__"},
]
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _imports(path: Path) -> set[str]:
    """The top-level encircle modules ``path`` imports from."""
    package = list(path.relative_to(SRC.parent).with_suffix("").parts)[:-1]  # __init__ too
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = base + (node.module.split(".") if node.module else [])
            else:
                target = node.module.split(".") if node.module else []
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("encircle."):
                    found.add(alias.name.split(".")[1])
            continue
        else:
            continue
        if target[:1] == ["encircle"] and len(target) > 1:
            found.add(target[1])
    return found


def _owner(path: Path) -> str:
    rel = path.relative_to(SRC).parts
    return "__init__" if rel == ("__init__.py",) else rel[0].removesuffix(".py")


MODULES = sorted(p for p in SRC.rglob("*.py") if p.name != "__main__.py")


def test_every_module_has_a_layer():
    missing = sorted({_owner(p) for p in MODULES} - set(RANK))
    assert not missing, f"give these top-level modules a layer in LAYERS: {missing}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_imports_only_go_down(path):
    owner = _owner(path)
    upward = sorted(t for t in _imports(path) - {owner} if RANK.get(t, -1) >= RANK[owner])
    assert not upward, f"{path.relative_to(SRC)} ({owner}, layer {RANK[owner]}) imports {upward} from its layer or above"
