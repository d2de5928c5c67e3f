"""synth and detector share files, not imports: checked from the code's own import statements.

Every module of ``synth/``, ``detector/`` and ``rawsight_format/`` is parsed with ``ast``;
``import`` / ``from ... import`` statements (at any depth, relative ones resolved) and
``importlib.import_module("...")`` / ``__import__("...")`` calls with a constant name are
collected. synth may not import detector, detector may not import synth, and the format
package imports neither.

Inside synth, the rooms follow the stages data flows through (README.md, "Layout"):
``synth.errors`` / ``synth.units`` (the base) <- ``synth.scene`` <- ``synth.render``; the base
<- ``synth.sensor`` (pure numpy: no scenes, no renders); all of them <- ``synth.dataset``;
``synth.analysis`` reads files with the sensor package (and writes its test datasets with
``synth.dataset.writer``); only ``synth.commands`` and ``synth.cli`` import everything. And no
module imports itself back through others (no import circles, function-level imports counted).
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


# --------------------------------------------------------------------------- synth's rooms

#: Each room of synth and the rooms it may import (its own room always).
ROOMS = {
    "synth.base": set(),
    "synth.scene": {"synth.base"},
    "synth.library": {"synth.base", "synth.scene"},
    "synth.render": {"synth.base", "synth.scene", "synth.library"},
    "synth.sensor": {"synth.base"},
    "synth.dataset": {"synth.base", "synth.scene", "synth.library", "synth.render",
                      "synth.sensor"},
    "synth.analysis": {"synth.base", "synth.sensor", "synth.dataset.writer"},
    "synth.commands": {"synth.base", "synth.scene", "synth.render", "synth.sensor",
                       "synth.dataset", "synth.analysis", "synth.library"},
}
BASE_MODULES = ("synth", "synth.errors", "synth.units")


def room_of(module: str) -> str | None:
    """The room of a synth module (``synth.cli`` is the commands'), None outside synth.

    >>> room_of("synth.sensor.dng"), room_of("synth.units"), room_of("numpy")
    ('synth.sensor', 'synth.base', None)
    """
    if module in BASE_MODULES:
        return "synth.base"
    if module == "synth.cli":
        return "synth.commands"
    for room in ROOMS:
        if module == room or module.startswith(room + "."):
            return room
    return None


def module_graph(packages=PACKAGES) -> dict[str, list[tuple[int, str]]]:
    """Every module of ``packages`` -> ``(line, module of this repository it imports)``.

    ``from PKG import NAME`` counts as ``PKG.NAME`` when that is a module, else as ``PKG``.
    """
    modules = {module_name(path): path for package in packages
               for path in sorted((ROOT / package).rglob("*.py"))}
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        is_package = path.name == "__init__.py"
        edges = set(imported_modules(path.read_text(encoding="utf-8"), name, is_package))
        for node in ast.walk(tree):  # from PKG import MODULE, ...: the modules, not PKG
            if isinstance(node, ast.ImportFrom):
                base = imported_modules(ast.unparse(node), name, is_package)[0][1]
                submodules = [f"{base}.{a.name}" for a in node.names
                              if f"{base}.{a.name}" in modules]
                edges |= {(node.lineno, m) for m in submodules}
                if len(submodules) == len(node.names):
                    edges.discard((node.lineno, base))
        graph[name] = sorted({(ln, n) for ln, n in edges if n in modules and n != name})
    return graph


def room_violations(graph) -> list[str]:
    out = []
    for module, edges in graph.items():
        room = room_of(module)
        if room is None:
            continue
        allowed = ROOMS[room] | {room}
        for line, imported in edges:
            target = room_of(imported)
            if target is None or target in allowed or any(
                    imported == a or imported.startswith(a + ".") for a in allowed):
                continue
            out.append(f"{module}:{line} ({room}) imports {imported} ({target})")
    return out


def test_synth_rooms_import_only_the_rooms_below_them():
    graph = module_graph(("synth",))
    assert room_violations(graph) == []
    # every module is in a room, and every room holds modules (the table is not stale)
    assert all(room_of(m) for m in graph)
    assert {room_of(m) for m in graph} == set(ROOMS)


def test_the_room_rule_can_fail():
    graph = module_graph(("synth",))
    # the sensor package reading a scene, scene reaching for the dataset writer: both caught
    graph["synth.sensor.exposure"] = [*graph["synth.sensor.exposure"], (1, "synth.scene.data")]
    graph["synth.scene.sampler"] = [*graph["synth.scene.sampler"], (2, "synth.dataset.item")]
    graph["synth.render.labels"] = [*graph["synth.render.labels"], (3, "synth.sensor")]
    assert room_violations(graph) == [
        "synth.render.labels:3 (synth.render) imports synth.sensor (synth.sensor)",
        "synth.scene.sampler:2 (synth.scene) imports synth.dataset.item (synth.dataset)",
        "synth.sensor.exposure:1 (synth.sensor) imports synth.scene.data (synth.scene)"]


def test_the_scanner_sees_every_kind_of_import():
    source = '''
import numpy
import detector.rawmeta as rm
from synth.sensor.dng import write_dng

def late():
    from ..data import CATEGORIES
    from . import camera
    importlib.import_module("synth.dataset.generate")
    __import__("detector")
'''
    names = [n for _, n in imported_modules(source, "detector.engine.train")]
    assert names == ["numpy", "detector.rawmeta", "synth.sensor.dng", "detector.data",
                     "detector.engine", "synth.dataset.generate", "detector"]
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
