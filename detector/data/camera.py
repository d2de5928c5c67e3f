"""Camera parameters as the model sees them.

Photographers think in stops, so the four settings are first mapped to log space:
``log2(iso)``, ``log2(exposure_time_s)``, ``log2(f_number)`` (all in stops) and
``log(focal_length_mm)``; then standardised with the mean and standard deviation of the
training split (:class:`CameraStats`, saved with the model and the run).

Tensor shapes: a batch of settings is ``B x 4`` in the order of :data:`CAMERA_KEYS`,
physical units (ISO, seconds, F-number, millimetres).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Literal, Mapping, Sequence

import numpy as np

from rawsight_format.camera import CAMERA_KEYS, is_camera_value, parse_camera_value

from ..errors import InputError

FillPolicy = Literal["error", "median"]


def camera_vector(camera: Mapping[str, float | None], *, where: str = "",
                  fill: Mapping[str, float] | None = None) -> np.ndarray:
    """The 4 physical settings of one image as float64 ``[iso, t_s, N, f_mm]``.

    Values are read with :func:`rawsight_format.camera.parse_camera_value` (any numeric
    type, ``"1/500"``). A missing, non-finite or non-positive value raises
    :class:`InputError` naming ``where`` (the file) and the key, unless ``fill`` gives a
    value for that key.

    >>> camera_vector({"iso": np.float32(400), "exposure_time_s": "1/500", "f_number": 8,
    ...                "focal_length_mm": 35.0}).tolist()
    [400.0, 0.002, 8.0, 35.0]
    """
    out = np.empty(4, dtype=np.float64)
    for i, key in enumerate(CAMERA_KEYS):
        v = camera.get(key) if camera is not None else None
        if not is_camera_value(v):
            if fill is not None and key in fill:
                v = fill[key]
            else:
                raise InputError(f"{where or 'camera settings'}: {key} is {v!r}; need a positive "
                                 "finite number (or choose a fill policy for missing values)")
        out[i] = parse_camera_value(v, key, where)
    return out


def log_camera(values: np.ndarray) -> np.ndarray:
    """Map ``... x 4`` physical settings to log space (stops; log for focal length).

    >>> log_camera(np.array([100.0, 0.5, 2.0, 1.0])).tolist()
    [6.643856189774724, -1.0, 1.0, 0.0]
    """
    values = np.asarray(values, dtype=np.float64)
    out = np.empty_like(values)
    out[..., 0] = np.log2(values[..., 0])
    out[..., 1] = np.log2(values[..., 1])
    out[..., 2] = np.log2(values[..., 2])
    out[..., 3] = np.log(values[..., 3])
    return out


@dataclass(frozen=True)
class CameraStats:
    """Mean and standard deviation of the log-space settings over a training split."""

    mean: tuple[float, float, float, float]
    std: tuple[float, float, float, float]

    @classmethod
    def fit(cls, vectors: Iterable[Sequence[float]], min_std: float = 1e-3) -> "CameraStats":
        """Statistics of physical setting vectors (each ``[iso, t_s, N, f_mm]``).

        A parameter that does not vary gets std ``1`` so it maps to 0, not to infinity.
        """
        arr = np.asarray(list(vectors), dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != 4 or len(arr) == 0:
            raise InputError("camera statistics need at least one image with 4 settings")
        logs = log_camera(arr)
        mean = logs.mean(axis=0)
        std = logs.std(axis=0)
        std = np.where(std < min_std, 1.0, std)
        return cls(tuple(float(v) for v in mean), tuple(float(v) for v in std))

    @classmethod
    def identity(cls) -> "CameraStats":
        return cls((0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0))

    def to_dict(self) -> dict:
        return {"keys": list(CAMERA_KEYS), "mean": list(self.mean), "std": list(self.std)}

    @classmethod
    def from_dict(cls, d: Mapping) -> "CameraStats":
        try:
            mean, std = tuple(float(v) for v in d["mean"]), tuple(float(v) for v in d["std"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"camera statistics are malformed: {exc}") from None
        if len(mean) != 4 or len(std) != 4 or not all(math.isfinite(v) for v in mean + std) \
                or min(std) <= 0:
            raise InputError("camera statistics need 4 finite means and 4 positive stds")
        return cls(mean, std)

    def normalise(self, values: np.ndarray) -> np.ndarray:
        """``... x 4`` physical settings -> standardised log features."""
        return (log_camera(values) - np.asarray(self.mean)) / np.asarray(self.std)
