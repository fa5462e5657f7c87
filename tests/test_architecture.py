"""The package's import graph: imports flow one way (no circle) and no module imports another's
private (underscore) names; the trim path's steps import only the steps before them."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import glider_casadi

PACKAGE = Path(glider_casadi.__file__).parent
TRIM_STEPS = ("request", "polar", "start", "solve", "verify")  # the order a trim request walks


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    """(module imported, names taken from it) for every import of a file, at any depth (lazy
    imports inside functions count: they close circles all the same), except those for type
    checkers only."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    tree = ast.parse(path.read_text())
    typing_only = {  # imports under ``if TYPE_CHECKING:`` never run
        id(inner)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING"
        for inner in ast.walk(node)
    }
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out += [(alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            out.append((base, [alias.name for alias in node.names]))
    return out


def _graph() -> dict[str, set[str]]:
    """Edges module -> module within the package (``from a import b`` points at a.b when that is a
    module, else at a)."""
    graph: dict[str, set[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        edges = graph.setdefault(_module_name(path), set())
        for base, names in _imports(path):
            if not base.startswith("glider_casadi"):
                continue
            submodules = [f"{base}.{n}" for n in names if _is_module(f"{base}.{n}")]
            edges.update(submodules or [base])
            if submodules and len(submodules) < len(names):
                edges.add(base)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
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
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_import_graph_has_no_circle():
    assert _cycles(_graph()) == []


def test_the_cycle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_imports_private_names_of_another():
    private = [
        f"{_module_name(path)}: from {base} import {name}"
        for path in sorted(PACKAGE.rglob("*.py"))
        for base, names in _imports(path)
        if base.startswith("glider_casadi")
        for name in names
        if name.startswith("_") and not name.startswith("__")
    ]
    assert private == []


def test_the_trim_steps_import_only_earlier_steps():
    graph = _graph()
    for k, step in enumerate(TRIM_STEPS):
        later = {f"glider_casadi.trim.{s}" for s in TRIM_STEPS[k + 1 :]} | {
            f"glider_casadi.trim.{s}" for s in ("glide", "spiral", "envelope", "branches", "batch")
        }
        assert not graph[f"glider_casadi.trim.{step}"] & later, step


def test_the_model_builder_does_not_reach_into_interfaces():
    graph = _graph()
    assert not {m for m in graph["glider_casadi.dynamics"] if m.startswith("glider_casadi.interfaces")}
