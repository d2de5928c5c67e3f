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
                                 "finite number (--fill-policy median fills a missing value; "
                                 f"detector predict and evaluate also take --camera {key}=VALUE)")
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
    """Mean and standard deviation of the log-space settings over a training split, and the
    median of each physical setting (``None`` in checkpoints written before it was kept):
    the values ``--fill-policy median`` fills a missing setting with."""

    mean: tuple[float, float, float, float]
    std: tuple[float, float, float, float]
    median: tuple[float, float, float, float] | None = None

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
        median = np.median(arr, axis=0)
        return cls(tuple(float(v) for v in mean), tuple(float(v) for v in std),
                   tuple(float(v) for v in median))

    @classmethod
    def identity(cls) -> "CameraStats":
        return cls((0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0))

    def to_dict(self) -> dict:
        out = {"keys": list(CAMERA_KEYS), "mean": list(self.mean), "std": list(self.std)}
        if self.median is not None:
            out["median"] = list(self.median)
        return out

    def fill_values(self) -> tuple[dict[str, float], str]:
        """``({key: value}, what they are)``: the training medians, or for statistics saved
        without them, the centre of the normalisation (``2 ** mean`` of the log settings, a
        geometric mean, which the model sees as 0).

        >>> CameraStats((8.0, -6.0, 2.0, 3.0), (1.0,) * 4, (200.0, 0.02, 4.0, 20.0)).fill_values()
        ({'iso': 200.0, 'exposure_time_s': 0.02, 'f_number': 4.0, 'focal_length_mm': 20.0}, \
'the training data median')
        >>> CameraStats((8.0, -6.0, 2.0, 0.0), (1.0,) * 4).fill_values()[0]["iso"]
        256.0
        """
        if self.median is not None:
            return dict(zip(CAMERA_KEYS, self.median)), "the training data median"
        centre = (2.0 ** self.mean[0], 2.0 ** self.mean[1], 2.0 ** self.mean[2],
                  math.exp(self.mean[3]))
        return dict(zip(CAMERA_KEYS, centre)), "the training data geometric mean (this " \
            "checkpoint keeps no medians)"

    @classmethod
    def from_dict(cls, d: Mapping) -> "CameraStats":
        try:
            mean, std = tuple(float(v) for v in d["mean"]), tuple(float(v) for v in d["std"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"camera statistics are malformed: {exc}") from None
        if len(mean) != 4 or len(std) != 4 or not all(math.isfinite(v) for v in mean + std) \
                or min(std) <= 0:
            raise InputError("camera statistics need 4 finite means and 4 positive stds")
        median = None
        if d.get("median") is not None:
            try:
                median = tuple(parse_camera_value(v, k, "camera statistics' median")
                               for k, v in zip(CAMERA_KEYS, d["median"], strict=True))
            except (TypeError, ValueError):
                raise InputError("camera statistics' median needs 4 positive numbers") from None
        return cls(mean, std, median)

    def normalise(self, values: np.ndarray) -> np.ndarray:
        """``... x 4`` physical settings -> standardised log features."""
        return (log_camera(values) - np.asarray(self.mean)) / np.asarray(self.std)


#: Where a camera value used for a prediction came from.
CAMERA_SOURCES = ("file", "--camera", "fill")


def parse_camera_option(text: str | None, where: str = "--camera") -> dict[str, float]:
    """``"iso=800,exposure_time_s=1/60"`` (any subset of :data:`CAMERA_KEYS`) -> values.

    >>> parse_camera_option("iso=800,exposure_time_s=1/60")
    {'iso': 800.0, 'exposure_time_s': 0.016666666666666666}
    >>> parse_camera_option("aperture=2")
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: --camera: unknown setting 'aperture'; the settings are iso, exposure_time_s, f_number, focal_length_mm
    """
    out: dict[str, float] = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        key, sep, value = (s.strip() for s in part.partition("="))
        if not sep:
            raise InputError(f"{where}: {part.strip()!r} is not KEY=VALUE (e.g. iso=800)")
        if key not in CAMERA_KEYS:
            raise InputError(f"{where}: unknown setting {key!r}; the settings are "
                             f"{', '.join(CAMERA_KEYS)}")
        if key in out:
            raise InputError(f"{where}: {key} is given twice")
        out[key] = parse_camera_value(value, key, where)
    return out


def resolve_camera(file_camera: Mapping | None, given: Mapping[str, float] | None = None,
                   fill: Mapping[str, float] | None = None, *, where: str = ""
                   ) -> tuple[dict[str, float], dict[str, str]]:
    """The four settings of one image and where each came from (:data:`CAMERA_SOURCES`).

    ``given`` (``--camera``) wins over the file's value; ``fill`` (``--fill-policy
    median``) only replaces a value the file lacks (missing, zero, non-finite). A value
    that none of them gives is an :class:`InputError` naming ``where`` and the key.

    >>> resolve_camera({"iso": 100, "exposure_time_s": None, "f_number": 0},
    ...                {"f_number": 2.8}, {"exposure_time_s": 0.01, "focal_length_mm": 35.0})[1]
    {'iso': 'file', 'exposure_time_s': 'fill', 'f_number': '--camera', 'focal_length_mm': 'fill'}
    """
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    file_camera = file_camera or {}
    for key in CAMERA_KEYS:
        v = file_camera.get(key)
        if given and key in given:
            values[key], sources[key] = parse_camera_value(given[key], key, "--camera"), "--camera"
        elif is_camera_value(v):
            values[key], sources[key] = parse_camera_value(v, key, where), "file"
        elif fill and key in fill:
            values[key], sources[key] = parse_camera_value(fill[key], key, "fill"), "fill"
        else:
            raise InputError(f"{where or 'camera settings'}: no {key} in the file ({v!r}); give "
                             f"it with --camera {key}=VALUE or fill it from the checkpoint's "
                             "training statistics with --fill-policy median")
    return values, sources


def count_sources(sources: Iterable[Mapping[str, str]]) -> dict[str, dict[str, int]]:
    """Per key, how many images took their value from each source (for a dataset run).

    >>> count_sources([{"iso": "file"}, {"iso": "fill"}, {"iso": "file"}])
    {'iso': {'file': 2, 'fill': 1}}
    """
    out: dict[str, dict[str, int]] = {}
    for record in sources:
        for key, src in record.items():
            per = out.setdefault(key, {})
            per[src] = per.get(src, 0) + 1
    return out
