"""The import direction of design.md: lower layers never import higher ones."""

import ast
from pathlib import Path

import pytest
from conftest import ROOT

SRC = ROOT / "src" / "difo_cli"

# package, or module of a package split by job (SPLIT) -> the difo_cli parts it may import
SPLIT = {"runfiles", "launching"}
ALLOWED = {
    "errors": set(),
    "versions": set(),
    "diffusion": set(),
    "data": {"errors", "runfiles.files"},
    "runfiles.files": {"errors"},
    "runfiles.stopping": set(),
    # the run-file format, read without training code (analysis reads runs of any age with it)
    "runfiles.layout": {"errors"},
    "runfiles.rundir": {"recipes", "runfiles.files", "runfiles.layout", "errors", "versions"},
    "envs": {"envs", "data", "errors", "runfiles.files", "versions"},
    "rl": {"rl", "envs", "data", "errors"},
    "rewards": {"rewards", "data", "diffusion"},
    # the engine and the methods get a narrow TrainContext and a RunSink: never the recipe or the
    # run directory
    "engine": {"engine", "rewards", "rl", "data", "envs", "errors", "runfiles.stopping"},
    "methods": {"methods", "engine", "rewards", "diffusion", "rl", "data", "envs", "errors"},
    "recipes": {"errors", "methods", "rl"},
    "workflows": {"workflows", "data", "envs", "errors", "engine", "methods", "recipes", "rewards", "rl",
                  "runfiles.files", "runfiles.layout", "runfiles.rundir", "runfiles.stopping", "versions"},
    "launching.jobs": {"engine", "errors", "recipes", "rl", "runfiles.rundir", "runfiles.stopping",
                       "workflows"},
    "launching.sweeps": {"analysis", "errors", "recipes", "runfiles.files", "runfiles.layout",
                         "runfiles.rundir"},
    # reading and drawing run files, the paper's curves and the report read plain data, never
    # training code, so runs of any age read, plot and report (ANALYSIS: the direction inside)
    "analysis": {"analysis", "errors", "runfiles.files", "runfiles.layout"},
}
MAX_ROOT_MODULES = 4  # the rest of the package root is grouped by job into packages

# inside difo_cli.analysis: module -> the analysis modules it may import
ANALYSIS = {
    "text": set(),
    "stats": set(),
    "levels": set(),
    "paper": set(),
    "recipe_keys": set(),
    "curves": {"levels", "paper", "recipe_keys", "stats", "text"},
    "comparison": {"curves", "levels", "paper", "recipe_keys", "text"},
    "claims": {"comparison", "curves", "stats", "text"},
    "plots": {"claims", "curves", "stats"},
    "report": {"claims", "comparison", "curves", "levels", "paper", "plots", "stats", "text"},
}
# Third-party packages that train, simulate or validate recipes: the analysis package imports none
# of them, not even inside a function (its modules are imported without them in a fresh process
# by tests/test_report.py).
TRAINING_PACKAGES = {"torch", "stable_baselines3", "gymnasium", "gymnasium_robotics", "mujoco", "metaworld",
                     "minari", "diffusers", "ot", "ray", "cv2", "tensorboard", "pydantic"}


def is_module(dotted: str) -> bool:
    """``dotted`` (below difo_cli) names a module or package, not a name defined in one."""
    where = SRC.joinpath(*dotted.split("."))
    return where.with_suffix(".py").is_file() or where.is_dir()


def difo_imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
        if isinstance(node, ast.ImportFrom) and node.module:
            below = node.module.removeprefix("difo_cli").lstrip(".")
            names = [f"{node.module}.{a.name}" if is_module(f"{below}.{a.name}".lstrip(".")) else node.module
                     for a in node.names]
            if node.module == "difo_cli":  # a name defined in the package itself (its version)
                names = [n for n in names if n != "difo_cli"]
        found |= {_part(n) for n in names if n.startswith("difo_cli.")}
    return found


def _part(dotted: str) -> str:
    """``difo_cli.runfiles.rundir.RunDir`` → ``runfiles.rundir``; ``difo_cli.rl.agents`` → ``rl``."""
    parts = dotted.split(".")[1:]
    return ".".join(parts[:2]) if parts[0] in SPLIT and len(parts) > 1 else parts[0]


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layer_imports(layer: str) -> None:
    where = SRC.joinpath(*layer.split("."))
    paths = [where.with_suffix(".py")] if where.with_suffix(".py").exists() else sorted(where.rglob("*.py"))
    for path in paths:
        extra = difo_imports(path) - ALLOWED[layer] - {layer}
        assert not extra, f"{path.relative_to(SRC)} imports {extra}"


def _analysis_imports(path: Path) -> tuple[set[str], set[str]]:
    """The analysis modules ``path`` imports, and the top-level packages of all its imports."""
    inner, packages = set(), set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            packages |= {a.name.split(".")[0] for a in node.names}
            inner |= {a.name.split(".")[2] for a in node.names if a.name.startswith("difo_cli.analysis.")}
        elif isinstance(node, ast.ImportFrom) and node.module:
            packages.add(node.module.split(".")[0])
            if node.module == "difo_cli.analysis":
                inner |= {a.name for a in node.names}
            elif node.module.startswith("difo_cli.analysis."):
                inner.add(node.module.split(".")[2])
    return inner, packages


def test_the_analysis_package_keeps_its_direction_and_imports_no_training_code() -> None:
    modules = {p.stem: p for p in (SRC / "analysis").glob("*.py") if p.stem != "__init__"}
    assert set(modules) == set(ANALYSIS), "add the new analysis module to ANALYSIS"
    for name, path in modules.items():
        inner, packages = _analysis_imports(path)
        assert inner <= ANALYSIS[name], f"analysis/{name}.py imports {inner - ANALYSIS[name]}"
        assert not packages & TRAINING_PACKAGES, f"analysis/{name}.py imports {packages & TRAINING_PACKAGES}"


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


BACKEND_TYPES = {"SAC", "PPO", "SACConfig", "PPOConfig", "SupervisedPolicyConfig", "BaseAlgorithm",
                 "OffPolicyAlgorithm", "OnPolicyAlgorithm", "OTSAC", "IQLearnSAC"}


def _names(node: ast.AST) -> set[str]:
    """The class names an isinstance's second argument holds (a name, a tuple, a union)."""
    return {n.id if isinstance(n, ast.Name) else n.attr for n in ast.walk(node)
            if isinstance(n, ast.Name | ast.Attribute)}


def test_no_module_outside_rl_asks_which_algorithm_an_agent_or_config_is() -> None:
    """The RL backend has one home (rl/backends.py): elsewhere an agent's or a config's algorithm
    is asked of its backend, never told apart with isinstance (issue 42)."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        if path.relative_to(SRC).parts[0] == "rl":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            call = isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            if (call and node.func.id == "isinstance" and len(node.args) == 2  # type: ignore[attr-defined]
                    and _names(node.args[1]) & BACKEND_TYPES):  # type: ignore[attr-defined]
                found.append(f"{path.relative_to(SRC)}:{node.lineno}")
    assert not found, f"isinstance on an agent or RL config outside rl/: {found}"


def layer_of(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    if len(parts) == 1:
        return parts[0]
    return ".".join(parts[:2]) if parts[0] in SPLIT and parts[1] != "__init__" else parts[0]


def test_every_module_is_in_a_layer_and_the_root_keeps_at_most_four_modules() -> None:
    unchecked = {"cli", "__init__", "__main__"}  # the top, and the package's own files
    strays = {layer_of(p) for p in SRC.rglob("*.py")} - set(ALLOWED) - unchecked - SPLIT
    assert not strays, f"add {strays} to ALLOWED"
    root = sorted(p.stem for p in SRC.glob("*.py") if p.stem not in ("__init__", "__main__"))
    assert len(root) <= MAX_ROOT_MODULES, f"{len(root)} modules at the package root: {root}; group them"
