"""The camera-settings schema: keys, one validated type, one value parser.

The four settings, in this order, are the keys of ``detector inspect --json``, of
``meta/ID.json``'s ``camera`` object, of the DNG EXIF written by ``synth``, of the model's
camera vector and of the evaluation bins (units in the names):

``iso``, ``exposure_time_s`` (seconds), ``f_number``, ``focal_length_mm`` (millimetres).

Every reader of a camera value, from a command line, a config or a file, goes through
:func:`parse_camera_value`: a positive finite number, given as a number of any numeric type
(``int``, ``float``, ``numpy`` scalars) or as text, including a fraction such as ``"1/500"``.

>>> parse_camera_value("1/500", "exposure_time_s")
0.002
>>> CameraSettings.from_mapping({"iso": "400", "exposure_time_s": "1/250",
...                              "f_number": 5.6, "focal_length_mm": 35}).to_dict()
{'iso': 400.0, 'exposure_time_s': 0.004, 'f_number': 5.6, 'focal_length_mm': 35.0}
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import Any, Mapping

from .errors import InputError

CAMERA_KEYS = ("iso", "exposure_time_s", "f_number", "focal_length_mm")
#: The unit label of each setting (plot axes, tables): ISO speed, seconds, f-number, mm.
CAMERA_UNITS = {"iso": "ISO", "exposure_time_s": "s", "f_number": "f/", "focal_length_mm": "mm"}


def _number(value: Any) -> float | None:
    """``value`` as a float, or None when it is not a number / numeric text."""
    if isinstance(value, bool):
        return None
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, str):
        text = value.strip()
        num, sep, den = text.partition("/")
        try:
            if sep:
                top, bottom = float(num), float(den)
                return top / bottom if bottom != 0 else None
            return float(text)
        except ValueError:
            return None
    return None


def parse_camera_value(value: Any, key: str = "camera setting", where: str = "") -> float:
    """One camera setting as a positive finite float; :class:`InputError` otherwise.

    ``value``: a number (``int``, ``float``, ``np.float32``, ...) or text (``"400"``,
    ``"0.002"``, ``"1/500"``). ``key`` and ``where`` (a file, an option) name it in the
    error message.

    >>> parse_camera_value(__import__("numpy").float32(0.5))
    0.5
    >>> parse_camera_value("-1", "iso", "--bins")
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: --bins: iso is '-1'; need a positive finite number (e.g. 400 or 1/500)
    """
    v = _number(value)
    if v is None or not math.isfinite(v) or v <= 0:
        prefix = f"{where}: " if where else ""
        raise InputError(f"{prefix}{key} is {value!r}; need a positive finite number "
                         "(e.g. 400 or 1/500)")
    return v


def is_camera_value(value: Any) -> bool:
    """Whether :func:`parse_camera_value` accepts ``value``."""
    v = _number(value)
    return v is not None and math.isfinite(v) and v > 0


@dataclass(frozen=True)
class CameraSettings:
    """The four settings of one capture, validated (each positive and finite).

    Values are stored as floats, parsed with :func:`parse_camera_value` (so ``"1/500"``
    works here too).
    """

    iso: float
    exposure_time_s: float
    f_number: float
    focal_length_mm: float

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, parse_camera_value(getattr(self, f.name), f.name))

    @classmethod
    def from_mapping(cls, camera: Mapping[str, Any], where: str = "camera settings"
                     ) -> "CameraSettings":
        """From a dict keyed by :data:`CAMERA_KEYS`; a missing or bad key names ``where``."""
        if not isinstance(camera, Mapping):
            raise InputError(f"{where}: camera settings must be a mapping of "
                             f"{', '.join(CAMERA_KEYS)}, got {type(camera).__name__}")
        missing = [k for k in CAMERA_KEYS if camera.get(k) is None]
        if missing:
            raise InputError(f"{where}: no {', '.join(missing)} in the camera settings")
        return cls(**{k: parse_camera_value(camera[k], k, where) for k in CAMERA_KEYS})

    def to_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in CAMERA_KEYS}
