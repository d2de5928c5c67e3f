"""Progress for long jobs that reads well both on a terminal and in a log file.

On a terminal (the stream's ``isatty()``) :func:`progress_bar` is a tqdm bar. Anywhere else
(stderr redirected to a file, a pipe, CI) tqdm would write every frame with ``\\r`` into
the log, so it prints one plain line instead each time another ``every_percent`` of the
total is done, or ``every_s`` seconds after the last line, whichever comes first: the
items done, the rate and the time left::

    generate: 12/40 items (30%), 0.21 items/s, 2:13 left

:func:`write_line` prints a message beside a bar (``tqdm.write`` on a terminal, a plain
line otherwise). Both packages, ``synth`` and ``detector``, use this one implementation.

>>> import io
>>> log = io.StringIO()
>>> ticks = iter(range(0, 1000, 2))
>>> bar = progress_bar(total=4, desc="demo", stream=log, every_percent=50,
...                    clock=lambda: float(next(ticks)))
>>> for _ in range(4):
...     bar.update()
>>> bar.close()
>>> print(log.getvalue(), end="")
demo: 2/4 items (50%), 0.5 items/s, 0:04 left
demo: 4/4 items (100%), 0.5 items/s, done in 0:08
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any, Callable, Iterable, Iterator, TextIO


def is_terminal(stream: Any) -> bool:
    """Whether ``stream`` is an interactive terminal (False for files, pipes, StringIO)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed stream
        return False


def format_seconds(seconds: float) -> str:
    """``m:ss`` or ``h:mm:ss``.

    >>> format_seconds(5), format_seconds(133.4), format_seconds(3725)
    ('0:05', '2:13', '1:02:05')
    """
    if not math.isfinite(seconds):
        return "?"
    s = int(round(max(seconds, 0.0)))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class PlainProgress:
    """A progress counter that prints plain lines (see the module docstring).

    ``every_percent``: a line each time this share of ``total`` is passed (``None``: by time
    only); ``every_s``: a line when this long has passed since the last one; ``leave``: a
    last line on :meth:`close` (when anything was counted since the previous line).
    ``clock``: seconds, monotonic (a parameter for tests).
    """

    def __init__(self, iterable: Iterable | None = None, *, total: int | None = None,
                 desc: str = "", unit: str = "item", stream: TextIO | None = None,
                 every_percent: float | None = 10.0, every_s: float = 30.0, leave: bool = True,
                 disable: bool = False, clock: Callable[[], float] = time.monotonic) -> None:
        self.iterable = iterable
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)  # type: ignore[arg-type]
        self.total = total
        self.desc, self.unit = desc, unit
        self.stream = stream if stream is not None else sys.stderr
        self.every_percent, self.every_s = every_percent, float(every_s)
        self.leave, self.disable, self.clock = leave, disable, clock
        self.n = 0
        self.start = self.last_time = clock()
        self.last_n = 0
        self.closed = False

    def __iter__(self) -> Iterator:
        for item in self.iterable or ():
            yield item
            self.update()
        self.close()

    def __enter__(self) -> "PlainProgress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _percent_step(self) -> int | None:
        if not self.total or not self.every_percent:
            return None
        return max(1, math.ceil(self.total * self.every_percent / 100.0))

    def update(self, n: int = 1) -> None:
        """Count ``n`` more done; print a line when a step or ``every_s`` has passed."""
        self.n += n
        if self.disable:
            return
        now = self.clock()
        step = self._percent_step()
        crossed = step is not None and self.n // step > self.last_n // step
        if crossed or now - self.last_time >= self.every_s:
            self._line(now)

    def line(self, now: float | None = None) -> str:
        """The status line for the count so far."""
        now = self.clock() if now is None else now
        elapsed = max(now - self.start, 1e-9)
        rate = self.n / elapsed
        units = f"{self.unit}s" if not self.unit.endswith("s") else self.unit
        head = f"{self.desc}: " if self.desc else ""
        if self.total:
            text = (f"{head}{self.n}/{self.total} {units} ({100.0 * self.n / self.total:.0f}%), "
                    f"{rate:.3g} {units}/s, ")
            if self.n >= self.total:
                return text + f"done in {format_seconds(elapsed)}"
            left = (self.total - self.n) / rate if rate > 0 else float("inf")
            return text + f"{format_seconds(left)} left"
        return f"{head}{self.n} {units}, {rate:.3g} {units}/s, {format_seconds(elapsed)} so far"

    def _line(self, now: float) -> None:
        print(self.line(now), file=self.stream, flush=True)
        self.last_time, self.last_n = now, self.n

    def write(self, message: str) -> None:
        print(message, file=self.stream, flush=True)

    def set_postfix(self, *args, **kwargs) -> None:
        """Accepted for tqdm compatibility; plain lines carry no postfix."""

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        if self.leave and not self.disable and self.n != self.last_n:
            self._line(self.clock())


def progress_bar(iterable: Iterable | None = None, *, total: int | None = None,
                 desc: str = "", unit: str = "item", disable: bool = False,
                 stream: TextIO | None = None, every_percent: float | None = 10.0,
                 every_s: float = 30.0, leave: bool = True,
                 clock: Callable[[], float] = time.monotonic, **tqdm_options: Any):
    """A tqdm bar when ``stream`` (default stderr) is a terminal, else a
    :class:`PlainProgress`; used like tqdm (iterate it, or ``update()`` and ``close()``).
    ``tqdm_options`` (e.g. ``dynamic_ncols``) go to tqdm only."""
    stream = stream if stream is not None else sys.stderr
    if not disable and is_terminal(stream):
        from tqdm import tqdm

        return tqdm(iterable, total=total, desc=desc, unit=unit, file=stream, leave=leave,
                    **tqdm_options)
    return PlainProgress(iterable, total=total, desc=desc, unit=unit, stream=stream,
                         every_percent=every_percent, every_s=every_s, leave=leave,
                         disable=disable, clock=clock)


def write_line(message: str, stream: TextIO | None = None) -> None:
    """Print ``message`` without breaking a bar: ``tqdm.write`` on a terminal, else a line."""
    stream = stream if stream is not None else sys.stderr
    if is_terminal(stream):
        from tqdm import tqdm

        tqdm.write(message, file=stream)
    else:
        print(message, file=stream, flush=True)


__all__ = ["PlainProgress", "format_seconds", "is_terminal", "progress_bar", "write_line"]
