"""The one error type for bad input (``synth`` and ``detector`` report it in one sentence)."""


class InputError(ValueError):
    """Bad user input: a file, a value, a setting, a dataset. The message names it.

    ``synth.errors.InputError`` and ``detector.errors.InputError`` are this class, so an
    error raised while reading or writing the format is caught by either command line.
    """
