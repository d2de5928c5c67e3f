"""The code's shape: no import cycles between modules, and short functions in the training engine.

Imports are read with ``ast`` from every module of ``rawsight_format/``, ``detector/`` and
``synth/``: at any depth (inside functions and ``if TYPE_CHECKING:`` blocks too), relative
ones resolved, ``from PKG import NAME`` counted as an import of ``PKG.NAME`` where that is
a module. A cycle is a strongly connected group of two or more modules.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENGINE_MAX_FUNCTION_LINES = 120


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(source: str, module: str, is_package: bool, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``source`` (module ``module``) imports."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    names: list[str] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package[: len(package) - (node.level - 1)]
                                + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            subs = [f"{base}.{alias.name}" for alias in node.names]
            found = [s for s in subs if s in known]
            names += found if len(found) == len(subs) else found + [base]
    out = set()
    for name in names:
        parts = name.split(".")
        while parts and ".".join(parts) not in known:  # `import a.b.c` of a name in a.b
            parts.pop()
        if parts:
            out.add(".".join(parts))
    out.discard(module)
    return out


def import_graph(package: str, root: Path = ROOT) -> dict[str, set[str]]:
    """``{module: modules of the same package it imports}`` for ``root/package``."""
    paths = sorted((root / package).rglob("*.py"))
    known = {module_name(p, root) for p in paths}
    return {module_name(p, root): imports_of(p.read_text(encoding="utf-8"), module_name(p, root),
                                             p.name == "__init__.py", known)
            for p in paths}


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles of ``graph``: each strongly connected group of two or more modules
    (Tarjan's algorithm), sorted.

    >>> find_cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}, "d": set()})
    [['a', 'b']]
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                cycles.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(cycles)


@pytest.mark.parametrize("package", [
    "rawsight_format",
    "detector",
    "synth",
])
def test_no_import_cycles(package):
    assert find_cycles(import_graph(package)) == []


def test_the_cycle_finder_sees_cycles_through_late_and_package_imports(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def late():\n    from .sub import b\n")
    (pkg / "sub" / "b.py").write_text("from typing import TYPE_CHECKING\n"
                                      "if TYPE_CHECKING:\n    from ..c import C\n")
    (pkg / "c.py").write_text("import pkg.a\nfrom pkg import a\n")
    (pkg / "d.py").write_text("from .a import late\nfrom . import c\n")
    graph = import_graph("pkg", tmp_path)
    assert graph["pkg.a"] == {"pkg.sub.b"} and graph["pkg.d"] == {"pkg.a", "pkg.c"}
    assert find_cycles(graph) == [["pkg.a", "pkg.c", "pkg.sub.b"]]


def long_functions(folder: Path, limit: int) -> list[str]:
    """``path:line name (N lines)`` of every function or method in ``folder`` over ``limit``
    lines (from ``def`` to its last line)."""
    out = []
    for path in sorted(folder.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > limit:
                    out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    return out


def test_no_function_in_the_training_engine_is_over_120_lines():
    assert long_functions(ROOT / "detector" / "engine", ENGINE_MAX_FUNCTION_LINES) == []


def test_the_length_check_counts_whole_functions():
    # the check above is not vacuous: the engine has functions of tens of lines
    assert long_functions(ROOT / "detector" / "engine", 30)
