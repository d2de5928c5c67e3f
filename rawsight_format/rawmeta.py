"""Camera metadata of raw files: the one reader both ``synth`` and ``detector`` use.

The camera-settings schema (the keys of ``detector inspect --json``) is used
unchanged in dataset meta files, DNG EXIF, the model's camera vector and evaluation bins:

``iso``, ``exposure_time_s``, ``f_number``, ``focal_length_mm``.

Reading goes through rawpy/LibRaw (``raw.other``, ``raw_pattern``, black and white
levels). Where LibRaw cannot decode the image data (a truncated file, an unsupported
variant), the EXIF tags are read with ``exifread`` so the four camera parameters still
come out, with ``decodable=False``. This module never imports Mitsuba.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass
from fractions import Fraction
from typing import Any

from .camera import CAMERA_KEYS
COLOR_LETTERS = {0: "R", 1: "G", 2: "B", 3: "G"}


@dataclass
class RawMetadata:
    """What ``detector inspect`` reports for one file (``None`` where unknown)."""

    path: str
    make: str | None = None
    model: str | None = None
    iso: float | None = None
    exposure_time_s: float | None = None
    f_number: float | None = None
    focal_length_mm: float | None = None
    cfa_pattern: str | None = None
    black_level: float | None = None
    white_level: float | None = None
    width: int | None = None
    height: int | None = None
    decodable: bool = False
    error: str | None = None

    def camera(self) -> dict[str, float | None]:
        """The four camera settings, keyed by the shared schema."""
        return {k: getattr(self, k) for k in CAMERA_KEYS}

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _positive_or_none(value: Any) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    if not math.isfinite(v) or v <= 0:
        return None
    return v


def cfa_pattern_string(raw_pattern, color_desc: bytes | str = b"RGBG") -> str | None:
    """2x2 CFA pattern as a string such as ``"RGGB"`` from rawpy's ``raw_pattern``.

    >>> import numpy as np
    >>> cfa_pattern_string(np.array([[0, 1], [3, 2]]))
    'RGGB'
    """
    if raw_pattern is None:
        return None
    if isinstance(color_desc, bytes):
        color_desc = color_desc.decode("ascii", "replace")
    try:
        flat = [int(v) for v in list(raw_pattern[0][:2]) + list(raw_pattern[1][:2])]
    except (TypeError, IndexError):
        return None
    letters = []
    for v in flat:
        if 0 <= v < len(color_desc):
            letters.append(color_desc[v])
        else:
            letters.append(COLOR_LETTERS.get(v, "?"))
    s = "".join(letters)
    return s if set(s) <= {"R", "G", "B"} else None


def _read_with_rawpy(path: str, meta: RawMetadata) -> str | None:
    """Fill ``meta`` from LibRaw; return an error sentence when LibRaw refuses the file."""
    import rawpy

    try:
        raw = rawpy.imread(path)
    except (rawpy.LibRawError, OSError, ValueError) as exc:  # not a raw file LibRaw knows
        return f"LibRaw cannot open it ({type(exc).__name__}: {exc})"
    with raw:
        try:
            other = raw.other
            meta.iso = _positive_or_none(other.iso_speed)
            meta.exposure_time_s = _positive_or_none(other.shutter_speed)
            meta.f_number = _positive_or_none(other.aperture)
            meta.focal_length_mm = _positive_or_none(other.focal_length)
        except (AttributeError, rawpy.LibRawError):
            pass
        try:
            sizes = raw.sizes
            meta.width, meta.height = int(sizes.width), int(sizes.height)
        except (AttributeError, rawpy.LibRawError):
            pass
        try:
            meta.cfa_pattern = cfa_pattern_string(raw.raw_pattern, raw.color_desc)
        except (AttributeError, rawpy.LibRawError):
            pass
        try:
            blacks = list(raw.black_level_per_channel)
            meta.black_level = float(sum(blacks) / len(blacks)) if blacks else None
            meta.white_level = float(raw.white_level)
            if meta.black_level is not None and meta.white_level is not None \
                    and not 0 <= meta.black_level < meta.white_level:
                # LibRaw computes some black levels from masked pixels; in a truncated file
                # those are missing and the value is garbage. Say "unknown", not a lie.
                meta.black_level = None
        except (AttributeError, rawpy.LibRawError):
            pass
        try:
            img = raw.raw_image_visible
            meta.decodable = img is not None and img.size > 0
            if meta.decodable:
                meta.height, meta.width = int(img.shape[0]), int(img.shape[1])
        except (rawpy.LibRawError, MemoryError, ValueError, OSError) as exc:
            meta.decodable = False
            return f"LibRaw cannot decode the image data ({type(exc).__name__}: {exc})"
    return None


def _ratio(value: Any) -> float | None:
    """A float from an exifread value (Ratio, int, list of them)."""
    try:
        values = value.values
    except AttributeError:
        values = value
    if isinstance(values, (list, tuple)):
        if not values:
            return None
        values = values[0]
    try:
        if hasattr(values, "numerator"):
            den = values.denominator
            return _positive_or_none(Fraction(values.numerator, den)) if den else None
        return _positive_or_none(values)
    except (TypeError, ValueError, ZeroDivisionError):
        return None


def read_exif_camera(path: str) -> dict[str, Any]:
    """The camera settings and make/model from EXIF tags (exifread), ``{}`` if none.

    Looks at the EXIF sub-IFD first, then IFD0 (where some DNG writers put them).
    """
    import logging

    import exifread

    logging.getLogger("exifread").setLevel(logging.CRITICAL)  # it logs "File format not recognized."
    try:
        with open(path, "rb") as fh:
            tags = exifread.process_file(fh, details=False, extract_thumbnail=False)
    except Exception:  # exifread raises many kinds on garbage input
        return {}
    if not tags:
        return {}

    def first(*names):
        for n in names:
            if n in tags:
                return tags[n]
        return None

    out: dict[str, Any] = {}
    iso = first("EXIF ISOSpeedRatings", "EXIF PhotographicSensitivity",
                "Image ISOSpeedRatings", "EXIF RecommendedExposureIndex")
    out["iso"] = _ratio(iso) if iso is not None else None
    exp = first("EXIF ExposureTime", "Image ExposureTime")
    out["exposure_time_s"] = _ratio(exp) if exp is not None else None
    fn = first("EXIF FNumber", "Image FNumber")
    out["f_number"] = _ratio(fn) if fn is not None else None
    fl = first("EXIF FocalLength", "Image FocalLength")
    out["focal_length_mm"] = _ratio(fl) if fl is not None else None
    make = first("Image Make")
    model = first("Image Model")
    if make is not None:
        out["make"] = str(make).strip() or None
    if model is not None:
        out["model"] = str(model).strip() or None
    return out


def read_raw_metadata(path: str | os.PathLike) -> RawMetadata:
    """Camera metadata of one raw file; never raises for a bad file.

    On failure ``error`` holds one sentence naming the file and the problem. A file LibRaw
    cannot decode still yields its EXIF camera settings with ``decodable=False``.
    """
    path = os.fspath(path)
    meta = RawMetadata(path=path)
    if not os.path.exists(path):
        meta.error = f"{path}: no such file"
        return meta
    if os.path.isdir(path):
        meta.error = f"{path}: is a folder, not a raw file"
        return meta
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        meta.error = f"{path}: cannot be read ({exc.strerror})"
        return meta
    if size == 0:
        meta.error = f"{path}: the file is empty"
        return meta

    libraw_problem = _read_with_rawpy(path, meta)

    # EXIF fills what LibRaw left out, and gives exact rationals (1/15 s, not the float32
    # LibRaw stores) where both agree to float32 precision.
    exif = read_exif_camera(path)
    for key in CAMERA_KEYS:
        ours, theirs = getattr(meta, key), exif.get(key)
        if theirs is None:
            continue
        if ours is None or abs(ours - theirs) <= 1e-5 * max(abs(theirs), 1e-12):
            setattr(meta, key, float(theirs))
    for key in ("make", "model"):
        if getattr(meta, key) is None and exif.get(key):
            setattr(meta, key, exif[key])

    have_params = any(getattr(meta, k) is not None for k in CAMERA_KEYS)
    if not have_params:
        why = libraw_problem or "it holds no ISO, exposure time, F-number or focal length"
        meta.error = f"{path}: no readable camera parameters; {why}"
    return meta
