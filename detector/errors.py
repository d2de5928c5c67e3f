"""Errors that the ``detector`` command line reports as one clear sentence (exit code 2).

:class:`InputError` is the format package's: one type for bad input in every package.
"""

from rawsight_format.errors import InputError

__all__ = ["InputError"]
