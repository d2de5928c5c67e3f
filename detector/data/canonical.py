"""Small readers and writers of the canonical dataset format (``docs/dataset-format.md``).

Ids match ``[A-Za-z0-9_.-]+`` and paths read from files never leave the dataset folder.
JSON files are written atomically (temporary name, then ``os.replace``). No torch here:
``detector prepare``'s worker processes import this module.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any

from ..errors import InputError
from .voc import write_bytes_atomic

FORMAT = "rawsight-dataset"
FORMAT_VERSION = 1
ID_RE = re.compile(r"[A-Za-z0-9_.-]+")
MAX_JSON_BYTES = 200_000_000


def check_id(item_id: Any, where: str = "dataset") -> str:
    """``item_id`` if it is a valid dataset id, else :class:`InputError` naming ``where``.

    >>> check_id("2014_000001")
    '2014_000001'
    >>> check_id("../etc")
    Traceback (most recent call last):
    ...
    detector.errors.InputError: dataset: id '../etc' must match [A-Za-z0-9_.-]+ (no path separators)
    """
    if not isinstance(item_id, str) or not ID_RE.fullmatch(item_id) or set(item_id) == {"."}:
        raise InputError(f"{where}: id {item_id!r} must match [A-Za-z0-9_.-]+ "
                         "(no path separators)")
    return item_id


def inside(root: Path, relative: Any, where: str) -> Path:
    """``root / relative`` when it stays inside ``root``, else :class:`InputError`."""
    if not isinstance(relative, str) or not relative or "\x00" in relative:
        raise InputError(f"{where}: file path {relative!r} is not a relative path")
    rel = Path(relative)
    if rel.is_absolute() or ".." in rel.parts:
        raise InputError(f"{where}: file path {relative!r} leaves the dataset folder")
    full = (root / rel)
    try:
        full.resolve().relative_to(root.resolve())
    except ValueError:
        raise InputError(f"{where}: file path {relative!r} leaves the dataset folder") from None
    return full


def _reject_constant(name: str):
    raise ValueError(f"{name} is not valid JSON")


def read_json(path: str | os.PathLike, what: str = "JSON file") -> Any:
    """Parse a JSON file; a missing or corrupt file is an :class:`InputError` naming it.

    ``NaN`` / ``Infinity`` (Python's non-standard JSON) are rejected.
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_JSON_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(data) > MAX_JSON_BYTES:
        raise InputError(f"{path}: the {what} is too large")
    try:
        return json.loads(data, parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:  # Recursion: "[[[[..."
        raise InputError(f"{path}: the {what} is not valid JSON ({exc})") from None


def _finite(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def write_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 2) -> Path:
    """Write ``obj`` as JSON atomically; non-finite floats become ``null``."""
    text = json.dumps(_finite(obj), indent=indent, sort_keys=False, allow_nan=False)
    return write_bytes_atomic(path, (text + "\n").encode("utf-8"))


def read_manifest(root: str | os.PathLike) -> dict:
    """``manifest.json`` of a dataset folder, checked: format, version, ids."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: no such dataset folder")
    path = root / "manifest.json"
    m = read_json(path, "dataset manifest")
    if not isinstance(m, dict):
        raise InputError(f"{path}: the manifest must be a JSON object")
    if m.get("format") != FORMAT:
        raise InputError(f"{path}: format is {m.get('format')!r}, expected {FORMAT!r}")
    if m.get("format_version") != FORMAT_VERSION:
        raise InputError(f"{path}: format_version {m.get('format_version')!r} is not supported "
                         f"(this reader knows version {FORMAT_VERSION})")
    ids = m.get("ids")
    if not isinstance(ids, list):
        raise InputError(f"{path}: 'ids' must be a list of item ids")
    for i in ids:
        check_id(i, str(path))
    if len(set(ids)) != len(ids):
        raise InputError(f"{path}: 'ids' holds duplicates")
    return m


def read_id_list(path: str | os.PathLike, what: str = "split file") -> list[str]:
    """One id a line (blank lines and ``#`` comments ignored), each checked."""
    path = os.fspath(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc})") from None
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            out.append(check_id(line, path))
    return out


def write_id_list(path: str | os.PathLike, ids: list[str]) -> Path:
    return write_bytes_atomic(path, "".join(f"{i}\n" for i in ids).encode("utf-8"))


def software_version() -> str:
    try:
        from importlib.metadata import version

        return version("rawsight")
    except Exception:  # not installed (running from a checkout)
        return "0.1.0"
