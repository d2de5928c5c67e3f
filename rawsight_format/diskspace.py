"""A full disk, recognised and said in one sentence.

Writers of rawsight go through :mod:`rawsight_format.atomic`, so a write that fails for
want of space leaves the previous file (or none) under the final name. What is left is
telling the person: :func:`is_disk_full` recognises the failure (``ENOSPC`` / ``EDQUOT``
anywhere in the exception's chain, also after it crossed a process boundary as text), and
:class:`DiskFullError` carries the sentence, with :func:`format_bytes` for the sizes.

>>> is_disk_full(OSError(28, "No space left on device"))
True
>>> is_disk_full(RuntimeError("worker failed: [Errno 28] No space left on device"))
True
>>> is_disk_full(OSError(13, "Permission denied"))
False
>>> format_bytes(0), format_bytes(1536), format_bytes(3.5e9)
('0 B', '1.5 KB', '3.5 GB')
"""

from __future__ import annotations

import errno
import os
import shutil

from .errors import InputError

_FULL_ERRNOS = (errno.ENOSPC, errno.EDQUOT)
_FULL_TEXTS = ("No space left on device", "Disk quota exceeded")


class DiskFullError(InputError):
    """The disk (or quota) a job writes to is full; the message says where and what to do."""


def is_disk_full(exc: BaseException | None) -> bool:
    """Whether ``exc`` (or an exception it was raised from) is a full disk or quota."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, DiskFullError):
            return True
        if isinstance(exc, OSError) and exc.errno in _FULL_ERRNOS:
            return True
        if any(text in str(exc) for text in _FULL_TEXTS):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def format_bytes(n: float) -> str:
    """Bytes in B, KB, MB, GB, TB (powers of 1000), one decimal."""
    n = float(n)
    units = ("B", "KB", "MB", "GB", "TB")
    k = 0
    while abs(n) >= 1000 and k < len(units) - 1:
        n /= 1000
        k += 1
    return f"{int(n)} B" if k == 0 else f"{n:.1f} {units[k]}"


def free_bytes(path: str | os.PathLike) -> int | None:
    """Free space (bytes) of the filesystem holding ``path`` (its nearest existing parent),
    or None when it cannot be read."""
    p = os.path.abspath(os.fspath(path))
    while p and not os.path.exists(p):
        parent = os.path.dirname(p)
        if parent == p:
            break
        p = parent
    try:
        return int(shutil.disk_usage(p).free)
    except OSError:
        return None


__all__ = ["DiskFullError", "format_bytes", "free_bytes", "is_disk_full"]
