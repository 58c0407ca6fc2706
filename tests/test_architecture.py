"""The package's shape (DESIGN.md): no import cycle between modules, no private name
imported across modules, no file over 700 lines unless it is on the list of
single-concept files, and plotting modules that never switch matplotlib's backend.

The import graph is read from the source with :mod:`ast` (no module is imported). An
edge is any import statement, also one inside a function (how a result reaches its
plotting module, how the CLI defers heavy modules): a lazy import is still a dependency,
and data flows one way (DESIGN.md). Imports under ``if TYPE_CHECKING`` are annotations
only and do not count."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "cdhr_design"

#: files allowed over 700 lines because they hold one concept (name: why)
SINGLE_CONCEPT = {
    "models/multibody.py": "the recursive chain of eqs. (2.33)-(2.35): kinematics, "
                           "Newton-Euler and energy of one chain",
}
MAX_LINES = 700


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _resolve(module: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if _is_package(module) else module.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(tree: ast.Module):
    """Every import statement of a module, also those inside functions (a lazy import
    is still a dependency), except those under ``if TYPE_CHECKING``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child
            elif isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                stack.extend(child.orelse)
            else:
                stack.append(child)


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for mod, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in _imports(tree):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = _resolve(mod, node)
                targets = []
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    targets.append(sub if sub in MODULES else base)
            for t in targets:
                while t and t not in MODULES and "." in t:
                    t = t.rsplit(".", 1)[0]
                if t in MODULES and t != mod:
                    graph[mod].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def _is_ancestor_package(pkg: str, mod: str) -> bool:
    return mod.startswith(pkg + ".") and _is_package(pkg)


def test_no_import_cycle_between_modules():
    graph = _graph()
    # a package's __init__ re-exporting its own submodules is how packages work: drop the
    # edge from a submodule up to its own package's __init__ (Python imports the parent
    # first anyway), keep every other edge
    pruned = {m: {t for t in ts if not _is_ancestor_package(t, m)} for m, ts in graph.items()}
    assert _cycles(pruned) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_private_name_imported_across_modules():
    bad = []
    for mod, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        bad.append(f"{mod}: from {'.' * node.level}{node.module or ''} "
                                   f"import {a.name}")
    assert bad == []


def test_files_do_one_job():
    long = {str(p.relative_to(PKG)): n for p in PKG.rglob("*.py")
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert {k: v for k, v in long.items() if k not in SINGLE_CONCEPT} == {}


@pytest.mark.parametrize("path", sorted((PKG / "plotting").glob("*.py")), ids=lambda p: p.name)
def test_plotting_modules_do_not_switch_the_backend(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    calls = [ast.unparse(n) for n in ast.walk(tree) if isinstance(n, ast.Call)
             and ast.unparse(n.func) in ("matplotlib.use", "mpl.use", "plt.switch_backend")]
    assert calls == []
