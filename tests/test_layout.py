"""The import direction of design.md: lower layers never import higher ones."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "difo_cli"

# package (or module) -> difo_cli modules it may import
ALLOWED = {
    "diffusion": set(),
    "data": {"errors", "files"},
    "files": set(),
    "envs": {"envs", "data", "errors", "files", "versions"},
    "rl": {"rl", "envs", "data", "errors"},
    "methods": {"methods", "diffusion", "rl", "data", "envs", "errors", "recipes", "runs"},
}


def difo_imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        found |= {n.split(".")[1] for n in names if n.startswith("difo_cli.")}
    return found


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layer_imports(layer: str) -> None:
    paths = [SRC / f"{layer}.py"] if (SRC / f"{layer}.py").exists() else sorted((SRC / layer).rglob("*.py"))
    for path in paths:
        extra = difo_imports(path) - ALLOWED[layer]
        assert not extra, f"{path.relative_to(SRC)} imports {extra}"


def test_nothing_imports_the_cli() -> None:
    for path in SRC.rglob("*.py"):
        if path.name != "cli.py":
            assert "cli" not in difo_imports(path), path
