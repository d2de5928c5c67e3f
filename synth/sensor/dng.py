"""Write raw Bayer mosaics as DNG files that rawpy/LibRaw reads back bit-exactly.

Pillow's TIFF writer (a well-kept library) writes the IFDs: IFD0 carries the DNG tags
(CFA pattern, black and white level, ColorMatrix1, AsShotNeutral, Make/Model,
UniqueCameraModel, NoiseProfile) and the
EXIF sub-IFD (tag 34665) carries ISOSpeedRatings, ExposureTime, FNumber and FocalLength,
where LibRaw looks for them (``raw.other.iso_speed`` stays 0 when ISO sits in IFD0).
The write is atomic (:mod:`rawsight_format.atomic`).
"""

from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Literal, Sequence

import numpy as np

from rawsight_format.atomic import atomic_path
from rawsight_format.camera import parse_camera_value

from ..errors import InputError

if TYPE_CHECKING:
    from .profiles import SensorProfile

CFAPattern = Literal["RGGB", "GRBG", "GBRG", "BGGR"]
_CFA_CODES = {"R": 0, "G": 1, "B": 2}

# TIFF / DNG / EXIF tag numbers used here.
TAG_PHOTOMETRIC = 262
TAG_MAKE = 271
TAG_MODEL = 272
TAG_ORIENTATION = 274
TAG_SOFTWARE = 305
TAG_CFA_REPEAT_DIM = 33421
TAG_CFA_PATTERN = 33422
TAG_EXIF_IFD = 34665
TAG_DNG_VERSION = 50706
TAG_DNG_BACKWARD = 50707
TAG_UNIQUE_MODEL = 50708
TAG_CFA_PLANE_COLOR = 50710
TAG_CFA_LAYOUT = 50711
TAG_BLACK_LEVEL = 50714
TAG_WHITE_LEVEL = 50717
TAG_COLOR_MATRIX1 = 50721
TAG_AS_SHOT_NEUTRAL = 50728
TAG_CALIB_ILLUMINANT1 = 50778
TAG_NOISE_PROFILE = 51041
EXIF_EXPOSURE_TIME = 0x829A
EXIF_FNUMBER = 0x829D
EXIF_ISO = 0x8827
EXIF_VERSION = 0x9000
EXIF_FOCAL_LENGTH = 0x920A
PHOTOMETRIC_CFA = 32803
ILLUMINANT_D65 = 21


def _rational(value: float, max_den: int = 1_000_000):
    from PIL.TiffImagePlugin import IFDRational

    f = Fraction(value).limit_denominator(max_den)
    return IFDRational(f.numerator, f.denominator)


def _exposure_rational(t: float):
    """Exposure time as a rational, exact for 1/N shutter speeds."""
    from PIL.TiffImagePlugin import IFDRational

    if 0 < t < 1 and abs(1 / t - round(1 / t)) < 1e-6 * (1 / t):
        return IFDRational(1, int(round(1 / t)))
    return _rational(t)


def write_dng(
    path: str | os.PathLike,
    mosaic: np.ndarray,
    *,
    cfa_pattern: CFAPattern = "RGGB",
    black_level: int = 0,
    white_level: int = 4095,
    iso: float,
    exposure_time_s: float,
    f_number: float,
    focal_length_mm: float,
    make: str = "rawsight",
    model: str = "synthetic",
    color_matrix: Sequence[float] | None = None,
    as_shot_neutral: Sequence[float] = (1.0, 1.0, 1.0),
    software: str = "rawsight",
    unique_camera_model: str | None = None,
    noise_profile: Sequence[float] | None = None,
) -> Path:
    """Write ``mosaic`` (H x W uint16 CFA data in DN) as an uncompressed DNG.

    Args:
        mosaic: H x W array of raw values in DN (black level included), H and W even.
        cfa_pattern: colour of the 2 x 2 sites in reading order.
        black_level, white_level: in DN, as the camera writes them.
        iso, exposure_time_s, f_number, focal_length_mm: the camera settings (EXIF).
        color_matrix: ColorMatrix1, XYZ (D65) -> camera RGB, 9 numbers row-major; identity
            if None.
        as_shot_neutral: camera RGB of a neutral under the scene light (1 / white balance
            multipliers), 3 numbers.
        make, model: what made the file (synthetic files: the simulator, so that LibRaw
            applies no camera table of its own); ``unique_camera_model``: the camera it
            stands for (default ``make model``).
        noise_profile: DNG 1.3 NoiseProfile, ``S, O`` pairs (2 or 2 per CFA plane) of
            ``variance = S x + O``, ``x`` the value normalised to ``[0, 1]`` of white level.

    Returns the path written. Raises :class:`InputError` for impossible values.
    """
    from PIL import Image, TiffImagePlugin, TiffTags

    path = Path(path)
    mosaic = np.asarray(mosaic)
    if mosaic.ndim != 2 or mosaic.shape[0] % 2 or mosaic.shape[1] % 2:
        raise InputError(f"{path}: a DNG mosaic must be H x W with even sides, got {mosaic.shape}")
    if mosaic.dtype != np.uint16:
        if np.issubdtype(mosaic.dtype, np.floating) and not np.isfinite(mosaic).all():
            raise InputError(f"{path}: the mosaic holds NaN or infinite values")
        if mosaic.min() < 0 or mosaic.max() > 65535 or (
            np.issubdtype(mosaic.dtype, np.floating) and not np.array_equal(mosaic, np.round(mosaic))
        ):
            raise InputError(f"{path}: mosaic values must be integers in 0..65535")
        mosaic = mosaic.astype(np.uint16)
    if cfa_pattern not in ("RGGB", "GRBG", "GBRG", "BGGR"):
        raise InputError(f"{path}: unknown CFA pattern {cfa_pattern!r}")
    if not 0 <= black_level < white_level <= 65535:
        raise InputError(f"{path}: need 0 <= black_level < white_level <= 65535, "
                         f"got {black_level}, {white_level}")
    iso, exposure_time_s, f_number, focal_length_mm = (
        parse_camera_value(v, name, str(path)) for name, v in (
            ("iso", iso), ("exposure_time_s", exposure_time_s), ("f_number", f_number),
            ("focal_length_mm", focal_length_mm)))
    cm = list(color_matrix) if color_matrix is not None else [1, 0, 0, 0, 1, 0, 0, 0, 1]
    if len(cm) != 9 or len(as_shot_neutral) != 3:
        raise InputError(f"{path}: color_matrix needs 9 numbers and as_shot_neutral 3")
    if noise_profile is not None:
        noise_profile = [float(v) for v in noise_profile]
        if len(noise_profile) not in (2, 6) or not all(np.isfinite(noise_profile)) \
                or min(noise_profile) < 0:
            raise InputError(f"{path}: noise_profile needs 2 or 6 non-negative numbers")

    T = TiffTags
    ifd = TiffImagePlugin.ImageFileDirectory_v2()

    def put(tag: int, value, typ: int) -> None:
        ifd[tag] = value
        ifd.tagtype[tag] = typ

    put(TAG_PHOTOMETRIC, PHOTOMETRIC_CFA, T.SHORT)
    put(TAG_MAKE, make, T.ASCII)
    put(TAG_MODEL, model, T.ASCII)
    put(TAG_ORIENTATION, 1, T.SHORT)
    put(TAG_SOFTWARE, software, T.ASCII)
    put(TAG_CFA_REPEAT_DIM, (2, 2), T.SHORT)
    put(TAG_CFA_PATTERN, bytes(_CFA_CODES[c] for c in cfa_pattern), T.BYTE)
    put(TAG_DNG_VERSION, b"\x01\x04\x00\x00", T.BYTE)
    put(TAG_DNG_BACKWARD, b"\x01\x01\x00\x00", T.BYTE)
    put(TAG_UNIQUE_MODEL, unique_camera_model or f"{make} {model}", T.ASCII)
    put(TAG_CFA_PLANE_COLOR, b"\x00\x01\x02", T.BYTE)
    put(TAG_CFA_LAYOUT, 1, T.SHORT)
    put(TAG_BLACK_LEVEL, (int(black_level),), T.SHORT)
    put(TAG_WHITE_LEVEL, (int(white_level),), T.SHORT)
    put(TAG_COLOR_MATRIX1, tuple(_rational(float(v), 10000) for v in cm), T.SIGNED_RATIONAL)
    put(TAG_AS_SHOT_NEUTRAL, tuple(_rational(float(v), 100000) for v in as_shot_neutral),
        T.RATIONAL)
    put(TAG_CALIB_ILLUMINANT1, ILLUMINANT_D65, T.SHORT)
    if noise_profile is not None:
        put(TAG_NOISE_PROFILE, tuple(noise_profile), T.DOUBLE)
    exif = {
        EXIF_EXPOSURE_TIME: _exposure_rational(float(exposure_time_s)),
        EXIF_FNUMBER: _rational(float(f_number), 1000),
        EXIF_ISO: int(round(float(iso))),
        EXIF_VERSION: b"0230",
        EXIF_FOCAL_LENGTH: _rational(float(focal_length_mm), 1000),
    }
    put(TAG_EXIF_IFD, exif, T.LONG)

    image = Image.fromarray(np.ascontiguousarray(mosaic), mode=None)
    with atomic_path(path) as tmp:
        image.save(tmp, format="TIFF", tiffinfo=ifd)
    return path


def read_noise_profile(path: str | os.PathLike) -> list[float] | None:
    """The NoiseProfile tag (51041) of a DNG, or None (read with tifffile)."""
    import tifffile

    try:
        with tifffile.TiffFile(path) as tf:
            tag = tf.pages[0].tags.get(TAG_NOISE_PROFILE)
            return None if tag is None else [float(v) for v in np.ravel(tag.value)]
    except (tifffile.TiffFileError, OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the DNG ({exc})") from None


# --------------------------------------------------------------------------- who made it

#: DNG Make of every synthetic file: the simulator, so that LibRaw applies no camera table.
DNG_MAKE = "rawsight"


def dng_model(profile: SensorProfile) -> str:
    """DNG Model of a synthetic file: ``rawsight synth PROFILE``."""
    return f"rawsight synth {profile.name}"


def emulated_camera(profile: SensorProfile) -> str:
    """The emulated camera (DNG UniqueCameraModel), e.g. ``NIKON CORPORATION NIKON D3200``."""
    return f"{profile.make} {profile.model}"


def dng_identity(profile: SensorProfile) -> dict[str, str]:
    """Make, Model and UniqueCameraModel of every synthetic DNG (generate and flatfield)."""
    return {"make": DNG_MAKE, "model": dng_model(profile),
            "unique_camera_model": emulated_camera(profile)}
