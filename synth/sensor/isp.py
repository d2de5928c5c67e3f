"""A simple ISP: raw mosaic -> 8-bit sRGB rendition (the RGB baseline's input).

Steps, each a pure function named for what it does: normalise by black and white level,
demosaic (``colour-demosaicing``, Malvar 2004), white balance by the DNG AsShotNeutral,
camera RGB -> linear sRGB through the DNG ColorMatrix (XYZ D65 -> camera) inverted and
normalised so that the neutral maps to white, clip, sRGB transfer curve, 8 bits.
PASCAL RAW ships camera JPEGs beside its NEFs; this is the synthetic counterpart (no tone
curve, sharpening or noise reduction).

>>> import numpy as np
>>> mosaic = np.full((4, 4), 2000, dtype=np.uint16)
>>> render_srgb8(mosaic, cfa_pattern="RGGB", black_level=0, white_level=4000).shape
(4, 4, 3)
"""

from __future__ import annotations

from typing import Literal, Sequence

import numpy as np

from ..errors import InputError
from .model import REC709_TO_XYZ

CFAPattern = Literal["RGGB", "GRBG", "GBRG", "BGGR"]
XYZ_TO_REC709 = np.linalg.inv(REC709_TO_XYZ)


def normalise_raw(mosaic: np.ndarray, black_level: float, white_level: float) -> np.ndarray:
    """``(value - black) / (white - black)`` as float64, not clipped (``H x W``)."""
    if not white_level > black_level:
        raise InputError(f"white level {white_level} must exceed black level {black_level}")
    return (np.asarray(mosaic, dtype=np.float64) - black_level) / (white_level - black_level)


def demosaic(cfa: np.ndarray, cfa_pattern: CFAPattern = "RGGB") -> np.ndarray:
    """``H x W`` CFA -> ``H x W x 3`` camera RGB (Malvar-He-Cutler 2004, colour-demosaicing).

    The mosaic is first padded by 2 sites with whole-sample reflection, which keeps the
    CFA phase (the library's own border handling mixes colours at the edges).
    """
    from colour_demosaicing import demosaicing_CFA_Bayer_Malvar2004

    padded = np.pad(np.asarray(cfa, dtype=np.float64), 2, mode="reflect")
    rgb = demosaicing_CFA_Bayer_Malvar2004(padded, cfa_pattern)
    return np.asarray(rgb, dtype=np.float64)[2:-2, 2:-2]


def sos_exposure_gain(lens_transmission: float = 0.9, meter_calibration_k: float = 12.5) -> float:
    """Linear gain that renders a metered mid-grey at sRGB 118/255 (ISO 12232 SOS).

    With a reflected-light meter (``K``) and ISO 12232 saturation-based sensitivity, a
    metered uniform subject lands at ``(pi / 4) T K / 78`` of the raw range (~11 % for
    ``T = 0.9``); cameras' JPEG renditions put it at 18 % linear (118/255 in sRGB).

    >>> round(sos_exposure_gain(0.9), 3)
    1.589
    """
    metered = (np.pi / 4.0) * lens_transmission * meter_calibration_k / 78.0
    return float(0.18 / metered)


def camera_to_srgb_matrix(color_matrix: Sequence[float] | None,
                          as_shot_neutral: Sequence[float]) -> np.ndarray:
    """``3 x 3`` white-balanced camera RGB -> linear sRGB (rows sum to 1: white stays white).

    ``color_matrix``: DNG ColorMatrix1 (XYZ D65 -> camera), 9 numbers; identity if None.
    """
    cm = np.eye(3) if color_matrix is None else np.asarray(color_matrix, dtype=np.float64).reshape(3, 3)
    neutral = np.asarray(as_shot_neutral, dtype=np.float64)
    m = XYZ_TO_REC709 @ np.linalg.inv(cm) @ np.diag(neutral)
    return m / m.sum(axis=1, keepdims=True)


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer curve (IEC 61966-2-1) of linear values in [0, 1].

    >>> float(srgb_encode(np.array(0.18)).round(4))
    0.4614
    """
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def render_srgb8(mosaic: np.ndarray, *, cfa_pattern: CFAPattern = "RGGB", black_level: float,
                 white_level: float, as_shot_neutral: Sequence[float] = (1.0, 1.0, 1.0),
                 color_matrix: Sequence[float] | None = None,
                 exposure_gain: float = 1.0) -> np.ndarray:
    """Raw ``H x W`` mosaic (DN) -> ``H x W x 3`` uint8 sRGB.

    ``exposure_gain`` multiplies the linear image before the transfer curve (1: the raw
    exposure as metered, mid-grey near 18 % of the range).
    """
    cfa = normalise_raw(mosaic, black_level, white_level)
    neutral = np.asarray(as_shot_neutral, dtype=np.float64)
    if neutral.shape != (3,) or not (neutral > 0).all():
        raise InputError(f"as_shot_neutral must be 3 positive numbers, got {as_shot_neutral!r}")
    rgb = demosaic(np.clip(cfa, 0.0, 1.0), cfa_pattern)
    # White balance: the neutral becomes (1, 1, 1); clipping afterwards turns clipped
    # highlights white instead of tinted (dcraw's default highlight mode).
    rgb = np.clip(rgb / (neutral / neutral[1]), 0.0, 1.0)
    out = rgb @ camera_to_srgb_matrix(color_matrix, neutral).T
    out = srgb_encode(out * exposure_gain)
    return np.round(out * 255.0).astype(np.uint8)
