"""The rawsight version recorded in datasets, checkpoints and runs."""

from __future__ import annotations

#: What :func:`rawsight_version` says when no ``rawsight`` distribution is installed.
UNKNOWN_VERSION = "unknown"


def rawsight_version() -> str:
    """The installed ``rawsight`` distribution's version, or ``"unknown"`` (a bare checkout).

    >>> isinstance(rawsight_version(), str)
    True
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rawsight")
    except PackageNotFoundError:
        return UNKNOWN_VERSION
