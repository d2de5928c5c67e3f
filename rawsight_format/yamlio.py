"""YAML files from strangers: one guarded reader for sensor profiles, scene configs and experiments.

:func:`read_yaml` reads a file as UTF-8 and parses it with ``yaml.safe_load`` (no Python
objects); every way a file can be bad is one :class:`InputError` sentence that names the
file: missing or unreadable (``cannot read the scene config (No such file or directory)``),
not UTF-8 text, not valid YAML (with the line and the problem where PyYAML gives them), or
nested too deeply to parse (``[[[[...``).

>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "x.yaml"
>>> _ = path.write_text("a: [1, 2]\\n")
>>> read_yaml(path, "scene config")
{'a': [1, 2]}
>>> _ = path.write_text("a: [1, 2\\n")
>>> read_yaml(path, "scene config")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
rawsight_format.errors.InputError: ...x.yaml: not valid YAML (line 2): expected ',' or ']', but got '<stream end>'
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .errors import InputError


def _a(noun: str) -> str:
    return ("an " if noun[:1].lower() in "aeiou" else "a ") + noun


def read_yaml(path: str | os.PathLike, what: str) -> Any:
    """The YAML document in ``path`` (``None`` for an empty file); ``what`` names the kind of
    file in the error messages (``"sensor profile"``, ``"scene config"``, ``"experiment
    file"``). Raises :class:`InputError` naming the file and the problem."""
    import yaml

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a UTF-8 text file, so not {_a(what)}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    try:
        return yaml.safe_load(text)
    except RecursionError:  # "[[[[..."
        raise InputError(f"{path}: not valid YAML (nested too deeply)") from None
    except yaml.YAMLError as exc:  # its message spans lines: say where and what, in one
        mark, problem = getattr(exc, "problem_mark", None), getattr(exc, "problem", None)
        line = f" (line {mark.line + 1})" if mark is not None else ""
        raise InputError(f"{path}: not valid YAML{line}"
                         + (f": {' '.join(str(problem).split())}" if problem else "")) from None
