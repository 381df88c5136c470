"""The package's layers import only downward (README 'Architecture'): every `rlsmc.*` import in
rlsmc/ — at module level or inside a function — names a layer at or below the importer's."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "rlsmc"
# Bottom to top; a module may import its own layer and those before it.
LAYERS = [
    "runtime",
    "dynamics",
    "control",
    "sim",
    "agent",
    "config",
    "evaluation",
    "reporting",
    "training",
]


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if a.name.startswith("rlsmc")]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("rlsmc"):
                found.append((node.lineno, node.module))
    return found


MODULES = sorted(p for p in PKG.rglob("*.py") if p.parent != PKG or p.name != "__init__.py")


def test_every_module_lives_in_a_layer():
    stray = [str(p.relative_to(PKG)) for p in MODULES if p.relative_to(PKG).parts[0] not in LAYERS]
    assert stray == [], f"modules outside the layers {LAYERS}: {stray}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_flow_downward(path):
    own = path.relative_to(PKG).parts[0]
    upward = [
        f"{path.relative_to(PKG)}:{line} imports {name}"
        for line, name in _imports(path)
        if _layer(name) in LAYERS and LAYERS.index(_layer(name)) > LAYERS.index(own)
    ]
    assert upward == []


def test_the_walker_sees_an_upward_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from rlsmc.training.trainer import train\n")
    assert _imports(bad) == [(2, "rlsmc.training.trainer")]
