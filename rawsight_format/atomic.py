"""Atomic file writing: the one helper every writer of rawsight uses.

A file is written under a temporary name in its own folder, ``.NAME.XXXXXXXXXXXX.tmp``
(or ``...tmp.png`` etc. where a library picks the format from the suffix), then renamed
into place with :func:`os.replace`. A reader therefore sees the old file or the new one,
never half of one; a killed writer leaves only a temporary, which
:func:`remove_temporaries` deletes and which no reader takes for data.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(d / "a.txt", "hello\\n").read_text()
'hello\\n'
>>> with atomic_path(d / "b.bin") as tmp:
...     _ = tmp.write_bytes(b"x")
>>> sorted(p.name for p in d.iterdir())
['a.txt', 'b.bin']
"""

from __future__ import annotations

import os
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator

TEMP_SUFFIX = ".tmp"


def is_temporary(path: Path) -> bool:
    """Whether ``path`` is named like a temporary of this module (``.NAME.XXXX.tmp*``)."""
    name = path.name
    return name.startswith(".") and (name.endswith(TEMP_SUFFIX) or f"{TEMP_SUFFIX}." in name)


def temporary_path(path: str | os.PathLike, suffix: str = TEMP_SUFFIX) -> Path:
    """A fresh temporary name beside ``path`` (``.NAME.XXXXXXXXXXXX.tmp``), which
    :func:`is_temporary` recognises and :func:`remove_temporaries` deletes."""
    path = Path(path)
    return path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}{suffix}")


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = TEMP_SUFFIX) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when the block ends.

    The block writes the temporary (``open``, ``fig.savefig``, ``torch.save``, ...). If it
    raises (also ``KeyboardInterrupt``), the temporary is deleted and ``path`` is left as
    it was. ``suffix`` ends the temporary's name, e.g. ``".tmp.png"`` for libraries that
    choose the format by extension. The folder is created if missing.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_path(path, suffix)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path`` as a :class:`Path`."""
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "xb") as fh:
        fh.write(data)
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def remove_temporaries(folders: Iterable[str | os.PathLike]) -> list[Path]:
    """Delete the temporaries an interrupted writer left in ``folders`` (not recursive)."""
    removed = []
    for folder in folders:
        folder = Path(folder)
        if not folder.is_dir():
            continue
        for path in sorted(folder.iterdir()):
            if is_temporary(path) and path.is_file():
                path.unlink()
                removed.append(path)
    return removed
