"""JSON files: deterministic bytes for the format, checked reading, atomic writing.

Format files (``meta/ID.json``, ``coco.json``, ``manifest.json``) are :func:`json_bytes`:
sorted keys, one-space indent, a trailing newline, no NaN, so the same content gives the
same bytes. Reports (metrics, predictions, run summaries) are written by
:func:`write_report_json`: keys in the order given, two-space indent, non-finite floats as
``null``.

>>> json_bytes({"b": 1, "a": [0.5]})
b'{\\n "a": [\\n  0.5\\n ],\\n "b": 1\\n}\\n'
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from .atomic import atomic_write_bytes
from .errors import InputError

#: Largest JSON file a reader parses (a 4259-image coco.json is a few MB).
MAX_JSON_BYTES = 200_000_000


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, (set, frozenset)):
        return sorted(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def json_bytes(obj: Any) -> bytes:
    """Deterministic JSON of a format file (sorted keys, 1-space indent, trailing newline).

    NaN or infinity raise ``ValueError``: a format file never holds them.
    """
    return (json.dumps(obj, indent=1, sort_keys=True, allow_nan=False, default=_json_default)
            + "\n").encode()


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write a format file (:func:`json_bytes`) atomically."""
    return atomic_write_bytes(path, json_bytes(obj))


def _finite(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def write_report_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 2) -> Path:
    """Write a report atomically: keys as given, non-finite floats become ``null``."""
    text = json.dumps(_finite(obj), indent=indent, sort_keys=False, allow_nan=False,
                      default=_json_default)
    return atomic_write_bytes(path, (text + "\n").encode("utf-8"))


def _reject_constant(name: str):
    raise ValueError(f"{name} is not valid JSON")


def read_json(path: str | os.PathLike, what: str = "JSON file") -> Any:
    """Parse a JSON file; a missing, unreadable or corrupt file is an :class:`InputError`.

    The message names the file and ``what`` it is. ``NaN`` / ``Infinity`` are rejected.
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_JSON_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder, not a {what}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(data) > MAX_JSON_BYTES:
        raise InputError(f"{path}: the {what} is too large")
    try:
        return json.loads(data, parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        raise InputError(f"{path}: the {what} is not valid JSON ({exc})") from None
