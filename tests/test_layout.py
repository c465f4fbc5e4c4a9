"""The import direction of design.md: lower layers never import higher ones."""

import ast
from pathlib import Path

import pytest
from conftest import ROOT

SRC = ROOT / "src" / "difo_cli"

# package (or module) -> difo_cli modules it may import
ALLOWED = {
    "diffusion": set(),
    "data": {"errors", "files"},
    "files": set(),
    "envs": {"envs", "data", "errors", "files", "versions"},
    "rl": {"rl", "envs", "data", "errors"},
    # methods get a narrow TrainContext and a RunSink: never the recipe or the run directory
    "methods": {"methods", "diffusion", "rl", "data", "envs", "errors"},
    "recipes": {"errors", "methods", "rl"},
    "runs": {"recipes", "rundata", "errors", "files", "versions"},
    "generation": {"data", "envs", "methods"},
    "workflows": {"workflows", "data", "envs", "errors", "files", "methods", "recipes", "rl", "runs",
                  "generation"},
    # plotting reads run files as plain data: never training code, so runs of any age plot
    "text": set(),
    "levels": {"errors"},
    "rundata": {"errors", "files"},
    "curves": {"errors", "files", "rundata", "levels", "text"},
    "plots": {"errors", "files", "rundata", "curves"},
}


def is_module(dotted: str) -> bool:
    """``dotted`` (below difo_cli) names a module or package, not a name defined in one."""
    where = SRC.joinpath(*dotted.split("."))
    return where.with_suffix(".py").is_file() or where.is_dir()


def difo_imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = ([f"difo_cli.{a.name}" for a in node.names if is_module(a.name)]
                     if node.module == "difo_cli" else [node.module])
        found |= {n.split(".")[1] for n in names if n.startswith("difo_cli.")}
    return found


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layer_imports(layer: str) -> None:
    paths = [SRC / f"{layer}.py"] if (SRC / f"{layer}.py").exists() else sorted((SRC / layer).rglob("*.py"))
    for path in paths:
        extra = difo_imports(path) - ALLOWED[layer]
        assert not extra, f"{path.relative_to(SRC)} imports {extra}"


def test_nothing_imports_the_cli() -> None:
    """Only the CLI prints: nothing but the CLI package itself and ``python -m difo_cli``
    imports it."""
    for path in SRC.rglob("*.py"):
        if SRC / "cli" not in path.parents and path != SRC / "__main__.py":
            assert "cli" not in difo_imports(path), path


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def top_level_imports(path: Path) -> tuple[set[str], bool]:
    """The difo_cli modules ``path`` imports when it is imported (not the lazy imports inside
    functions), and whether any of them sits under ``if TYPE_CHECKING``."""
    found, type_checking = set(), False
    tree = ast.parse(path.read_text())
    for node in tree.body:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            inner = [n for n in ast.walk(node) if isinstance(n, ast.ImportFrom) and n.module]
            type_checking = type_checking or any(n.module.startswith("difo_cli") for n in inner)
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("difo_cli"):
            base = node.module.removeprefix("difo_cli").lstrip(".")
            for alias in node.names:
                dotted = f"{base}.{alias.name}".lstrip(".")
                found.add(dotted if is_module(dotted) else base)
    return found, type_checking


def test_no_import_circle_and_no_type_checking_imports_below_the_cli() -> None:
    """The module graph is acyclic without ``TYPE_CHECKING`` tricks (the CLI may use them to keep
    heavy modules out of ``difo --help``)."""
    modules = {module_name(p): p for p in SRC.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        imports, type_checking = top_level_imports(path)
        assert not (type_checking and not name.startswith("cli")), f"{name} imports under TYPE_CHECKING"
        graph[name] = (imports - {""}) & set(modules)
    done: set[str] = set()

    def visit(name: str, trail: tuple[str, ...]) -> None:
        assert name not in trail, f"import circle: {' → '.join((*trail, name))}"
        if name in done:
            return
        for dep in sorted(graph[name]):
            visit(dep, (*trail, name))
        done.add(name)

    for name in sorted(graph):
        visit(name, ())
