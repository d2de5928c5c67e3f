"""synth and detector share files, not imports: checked from the code's own import statements.

Every module of ``synth/``, ``detector/`` and ``rawsight_format/`` is parsed with ``ast``;
``import`` / ``from ... import`` statements (at any depth, relative ones resolved) and
``importlib.import_module("...")`` / ``__import__("...")`` calls with a constant name are
collected. synth may not import detector, detector may not import synth, and the format
package imports neither.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("synth", "detector", "rawsight_format")
FORBIDDEN = {"synth": {"detector"}, "detector": {"synth"},
             "rawsight_format": {"synth", "detector"}}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import in ``source`` (of module ``module``)."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            found.append((node.lineno, name))
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            func = node.func
            called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if called in ("import_module", "__import__"):
                found.append((node.lineno, node.args[0].value))
    return found


def violations() -> list[str]:
    out = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            name = module_name(path)
            for line, imported in imported_modules(path.read_text(encoding="utf-8"), name,
                                                   path.name == "__init__.py"):
                if imported.split(".")[0] in FORBIDDEN[package]:
                    out.append(f"{path.relative_to(ROOT)}:{line} imports {imported}")
    return out


def test_synth_and_detector_do_not_import_each_other():
    assert violations() == []


def test_the_scanner_sees_every_kind_of_import():
    source = '''
import numpy
import detector.rawmeta as rm
from synth.dng import write_dng

def late():
    from ..data import CATEGORIES
    from . import camera
    importlib.import_module("synth.generate")
    __import__("detector")
'''
    names = [n for _, n in imported_modules(source, "detector.engine.train")]
    assert names == ["numpy", "detector.rawmeta", "synth.dng", "detector.data",
                     "detector.engine", "synth.generate", "detector"]
    assert [n for _, n in imported_modules("from . import errors", "synth", True)] == \
        ["synth"]


@pytest.mark.parametrize("package, dependency", [("synth", "rawsight_format"),
                                                 ("detector", "rawsight_format")])
def test_both_packages_use_the_format_package(package, dependency):
    # the rule above is not vacuous: the scan finds the imports that do exist
    seen = {imported.split(".")[0]
            for path in (ROOT / package).rglob("*.py")
            for _, imported in imported_modules(path.read_text(encoding="utf-8"),
                                                module_name(path), path.name == "__init__.py")}
    assert dependency in seen and package in seen
