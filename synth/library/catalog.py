"""The package's own data as plain dicts: a ``.sh3f`` catalog and a model's ``.mtl`` file.

A ``.sh3f`` file is a zip holding ``PluginFurnitureCatalog.properties`` (a Java properties
file: ``key#N=value`` for the N-th model: ``id``, ``name``, ``category``, ``creator``,
``model`` (the OBJ's path in the zip), ``width`` / ``depth`` / ``height`` in centimetres,
optionally ``modelRotation``, nine numbers row by row) and one folder per model with its
OBJ, MTL and textures.

>>> items = catalog_items(parse_properties("id#1=Scopia#suv\\nname#1=SUV\\nwidth#1=209.1\\n"))
>>> items["Scopia#suv"]["name"], items["Scopia#suv"]["width"]
('SUV', '209.1')
>>> parse_mtl("newmtl glass\\nKd 0.5 0.5 0.6\\nd 0.4\\n")["glass"]["d"]
0.4
"""

from __future__ import annotations

import re

from ..errors import InputError

CATALOG_NAME = "PluginFurnitureCatalog.properties"


def parse_properties(text: str) -> dict[str, str]:
    """A Java ``.properties`` file (``key=value`` or ``key: value`` lines, ``#`` / ``!``
    comments, ``\\`` line continuations and ``\\uXXXX`` escapes) as a dict."""
    out: dict[str, str] = {}
    logical: list[str] = []
    for raw in text.splitlines():
        line = raw.lstrip()
        if not logical and (not line or line[0] in "#!"):
            continue
        if line.endswith("\\") and not line.endswith("\\\\"):
            logical.append(line[:-1])
            continue
        logical.append(line)
        entry = "".join(logical)
        logical = []
        m = re.match(r"((?:[^=:\s\\]|\\.)+)\s*[=:]?\s*(.*)$", entry)
        if m:
            out[_unescape(m.group(1))] = _unescape(m.group(2))
    return out


def _unescape(s: str) -> str:
    s = re.sub(r"\\u([0-9a-fA-F]{4})", lambda m: chr(int(m.group(1), 16)), s)
    return re.sub(r"\\(.)", lambda m: {"n": "\n", "t": "\t"}.get(m.group(1), m.group(1)), s)


def catalog_items(props: dict[str, str]) -> dict[str, dict[str, str]]:
    """The models of a parsed catalog, by their ``id`` (``key#N`` entries grouped by N)."""
    by_number: dict[int, dict[str, str]] = {}
    for key, value in props.items():
        base, sep, number = key.rpartition("#")
        if sep and number.isdigit():
            by_number.setdefault(int(number), {})[base] = value
    return {d["id"]: d for _, d in sorted(by_number.items()) if "id" in d}


def _floats(parts: list[str], n: int, where: str) -> list[float]:
    try:
        values = [float(x) for x in parts[:n]]
    except ValueError:
        raise InputError(f"{where}: expected {n} numbers, got {' '.join(parts)!r}")
    if len(values) != n:
        raise InputError(f"{where}: expected {n} numbers, got {' '.join(parts)!r}")
    return values


def parse_mtl(text: str, where: str = "mtl") -> dict[str, dict]:
    """Materials of an OBJ ``.mtl`` file: ``{name: {"Kd": [r, g, b], "Ks": [...], "Ns": float,
    "d": opacity, "map_Kd": texture file or None}}`` (values as written; Kd defaults to
    0.8 grey, d to 1)."""
    mats: dict[str, dict] = {}
    cur: dict | None = None
    for raw in text.splitlines():
        parts = raw.strip().split()
        if not parts or parts[0].startswith("#"):
            continue
        key, rest = parts[0], parts[1:]
        if key == "newmtl":
            name = " ".join(rest)
            cur = mats.setdefault(name, {"Kd": [0.8, 0.8, 0.8], "Ks": [0.0, 0.0, 0.0],
                                         "Ns": 0.0, "d": 1.0, "map_Kd": None})
        elif cur is None:
            continue
        elif key in ("Kd", "Ks"):
            cur[key] = _floats(rest, 3, f"{where}: {key}")
        elif key in ("Ns", "d"):
            cur[key] = _floats(rest, 1, f"{where}: {key}")[0]
        elif key == "Tr":  # transparency, the inverse of d
            cur["d"] = 1.0 - _floats(rest, 1, f"{where}: Tr")[0]
        elif key == "map_Kd" and rest:
            cur["map_Kd"] = rest[-1]  # options (-s, -o ...) come before the file name
    return mats
