"""The house's layers run one way, and no modules import each other in a circle.

Every import statement of every source module counts, at module level or inside a
function (a lazy import is still a dependency). Layers, bottom to top (a module may
import its own layer and the layers below it, never one above):

- ``gtp_env``: ``checks``, ``io`` <- ``config``, ``registry``, ``kernels`` (compiled
  primitives on arrays) <- ``geometry`` <- ``model`` (the numpy reference of the game)
  <- ``render`` (presentation of the model's objects) <- ``envs`` (the PettingZoo /
  Gymnasium adapters) <- the package face ``gtp_env/__init__``;
- then the packages: ``gtp_env`` <- ``agents`` <- ``baselines`` <- ``gtp_udrive`` (the
  command line) <- ``benchmarks``.

``gtp_env`` also never *names* the packages above it (a string such as ``"agents"``
handed to ``import_module``): agents are found through an entry point.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("gtp_env", "agents", "baselines", "gtp_udrive", "benchmarks")

GTP_ENV_LAYERS = (
    ("gtp_env.checks", "gtp_env.io"),
    ("gtp_env.config", "gtp_env.registry", "gtp_env.kernels"),
    ("gtp_env.geometry",),
    ("gtp_env.model",),
    ("gtp_env.render",),
    ("gtp_env.envs",),
    ("gtp_env",),
)
PACKAGE_LAYERS = ("gtp_env", "agents", "baselines", "gtp_udrive", "benchmarks")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {
    _module_name(p): p
    for pkg in PACKAGES
    for p in sorted((ROOT / pkg).rglob("*.py"))
    if "__pycache__" not in p.parts
}


def _resolve(name: str) -> str | None:
    """The project module an imported dotted name refers to (None: not ours)."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str) -> set[str]:
    """Project modules that ``module`` imports (``from pkg import mod`` counts as pkg.mod
    when that is a module)."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            names = [f"{base}.{alias.name}" for alias in node.names] + [base]
        else:
            continue
        for name in names:
            target = _resolve(name)
            if target is not None and target != module:
                found.add(target)
    return found


GRAPH = {m: _imports(m) for m in MODULES}


def _rank(module: str) -> tuple[int, int]:
    top = module.split(".")[0]
    inner = 0
    if top == "gtp_env":
        for i, layer in enumerate(GTP_ENV_LAYERS):
            if any(module == p or module.startswith(p + ".") for p in layer if p != "gtp_env"):
                inner = i
                break
        else:
            inner = len(GTP_ENV_LAYERS) - 1  # the package face
    return PACKAGE_LAYERS.index(top), inner


def test_every_module_is_in_a_layer() -> None:
    assert len(MODULES) > 40
    for module in MODULES:
        assert module.split(".")[0] in PACKAGE_LAYERS


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_upward_import(module: str) -> None:
    upward = sorted(t for t in GRAPH[module] if _rank(t) > _rank(module))
    assert not upward, f"{module} imports a higher layer: {upward}"


def test_no_import_cycle() -> None:
    # Tarjan's strongly connected components over the import graph
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not cycles, f"modules that import each other in a circle: {cycles}"


def _string_constants(tree: ast.AST) -> list[str]:
    """String constants that are not docstrings."""
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    return [
        n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docstrings
    ]


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.split(".")[0] == "gtp_env"))
def test_gtp_env_never_names_the_packages_above(module: str) -> None:
    tree = ast.parse(MODULES[module].read_text())
    above = PACKAGE_LAYERS[1:]
    named = [
        s for s in _string_constants(tree) if any(s == p or s.startswith(p + ".") for p in above)
    ]
    assert not named, f"{module} names a package above gtp_env: {named}"


def test_the_checker_sees_known_edges_and_ranks() -> None:
    """The graph is real: known edges are found (so an empty result means something)."""
    assert "gtp_env.model.payoff" in GRAPH["gtp_env.envs.parallel"]
    assert "gtp_env.kernels.gap" in GRAPH["gtp_env.kernels.pair"]
    assert _rank("agents.gtp.solver") > _rank("gtp_env.model.payoff")
    assert _rank("gtp_env.envs.parallel") > _rank("gtp_env.model.payoff")
