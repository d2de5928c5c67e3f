"""A simple ISP: raw mosaic -> 8-bit sRGB rendition (the RGB baseline's input).

Steps, each a pure function named for what it does: normalise by black and white level,
white balance by the DNG AsShotNeutral on the mosaic itself (:func:`white_balance_cfa`),
clip every site to the white-balanced white of the rendition (:func:`clip_highlights`: the
level at which the first channel saturates, or the rendition's white when the exposure
gain clips lower, so a clipped highlight is neutral before any interpolation), demosaic
(``colour-demosaicing``, Malvar 2004), blend the colour next to areas clipped in every
channel towards grey (:func:`suppress_highlight_chroma`), camera RGB -> linear sRGB through the DNG ColorMatrix (XYZ D65 -> camera) inverted and
normalised so that the neutral maps to white, clip, sRGB transfer curve, 8 bits.
PASCAL RAW ships camera JPEGs beside its NEFs; this is the synthetic counterpart (no tone
curve, sharpening or noise reduction).

Clipping before demosaicing matters at saturated edges (lamps, lane markings): a clipped
site holds the white level of *its* channel, which after white balance differs per
channel (red and blue gains exceed 1), and Malvar's gradient correction carries those
differences into the neighbours as colour zippers. Until 2026-12 (issue 23) this module
demosaiced first and clipped after white balance; ``clip_before_demosaic=False`` keeps that
rendition for comparisons (docs/isp-highlights.png).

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


def cfa_site_gains(shape: tuple[int, int], cfa_pattern: CFAPattern,
                   gains_rgb: Sequence[float]) -> np.ndarray:
    """``H x W`` per-site gain: each site gets its CFA channel's entry of ``gains_rgb``.

    >>> cfa_site_gains((2, 4), "GRBG", (2.0, 1.0, 3.0)).tolist()
    [[1.0, 2.0, 1.0, 2.0], [3.0, 1.0, 3.0, 1.0]]
    """
    index = {"R": 0, "G": 1, "B": 2}
    tile = np.array([[gains_rgb[index[cfa_pattern[0]]], gains_rgb[index[cfa_pattern[1]]]],
                     [gains_rgb[index[cfa_pattern[2]]], gains_rgb[index[cfa_pattern[3]]]]],
                    dtype=np.float64)
    reps = (-(-shape[0] // 2), -(-shape[1] // 2))
    return np.tile(tile, reps)[:shape[0], :shape[1]]


def white_balance_gains(as_shot_neutral: Sequence[float]) -> np.ndarray:
    """Per-channel gains (R, G, B) that make the neutral ``(1, 1, 1)``: ``neutral_G / neutral``."""
    neutral = np.asarray(as_shot_neutral, dtype=np.float64)
    if neutral.shape != (3,) or not (neutral > 0).all():
        raise InputError(f"as_shot_neutral must be 3 positive numbers, got {as_shot_neutral!r}")
    return neutral[1] / neutral


def white_balance_cfa(cfa: np.ndarray, cfa_pattern: CFAPattern,
                      as_shot_neutral: Sequence[float]) -> np.ndarray:
    """``H x W`` normalised CFA -> white-balanced CFA (each site times its channel's gain)."""
    cfa = np.asarray(cfa, dtype=np.float64)
    return cfa * cfa_site_gains(cfa.shape, cfa_pattern, white_balance_gains(as_shot_neutral))


def highlight_clip_level(as_shot_neutral: Sequence[float], exposure_gain: float = 1.0) -> float:
    """The white-balanced level above which a site is clipped in the rendition.

    A raw value at the white level (1) of channel ``c`` is ``gain_c`` after white balance,
    so above ``min(gain)`` at least one channel is clipped and the colour is unknown; the
    rendition's ``exposure_gain`` (> 1) clips lower still, at ``min(gain) / exposure_gain``.

    >>> highlight_clip_level((0.5, 1.0, 0.4)), highlight_clip_level((0.5, 1.0, 0.4), 2.0)
    (1.0, 0.5)
    """
    return float(white_balance_gains(as_shot_neutral).min()) * min(1.0, 1.0 / exposure_gain)


def clip_highlights(cfa_wb: np.ndarray, clip_level: float) -> np.ndarray:
    """Clip a white-balanced CFA to ``[0, clip_level]`` (:func:`highlight_clip_level`):
    every channel to the same white, so clipped areas are neutral before the demosaic
    interpolates across them (dcraw's ``-H 0``, done before the demosaic, not after).

    >>> clip_highlights(np.array([[0.5, 1.7], [1.2, 2.6]]), 1.0).tolist()
    [[0.5, 1.0], [1.0, 1.0]]
    """
    return np.clip(cfa_wb, 0.0, clip_level)


def clipped_neighbourhood(cfa_wb: np.ndarray, clip_level: float, radius_px: int = 4
                          ) -> np.ndarray:
    """``H x W`` weight in ``[0, 1]``: 1 within ``radius_px`` sites (Chebyshev distance) of a
    2 x 2 window whose four sites (R, G, G, B) are all clipped, 2/3 and 1/3 one and two
    sites further, 0 beyond.

    Only windows clipped in every channel count: a lamp or a lane marking, not a bright red
    car whose red sites alone clip (its colour is known and stays). Malvar's 5 x 5 kernels
    reach 2 sites, and the knee clipping makes is one site wide, so its colour errors lie
    within 3 sites of the first clipped site, 4 of the first window clipped in all four.
    """
    from scipy.ndimage import maximum_filter, minimum_filter, uniform_filter

    clipped = (minimum_filter(np.asarray(cfa_wb), size=2, mode="nearest") >= clip_level
               ).astype(np.float64)
    near = maximum_filter(clipped, size=2 * radius_px + 3, mode="nearest")
    return np.clip(uniform_filter(near, size=3, mode="nearest"), 0.0, 1.0)


def suppress_highlight_chroma(rgb_wb: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Blend white-balanced ``H x W x 3`` RGB towards its neutral ``(R + 2 G + B) / 4`` by
    ``weight`` (``H x W``): the demosaic's colour errors at a clipped edge (the gradient
    correction overshoots at the knee clipping makes) become grey instead of zippers."""
    grey = (rgb_wb[..., 0] + 2.0 * rgb_wb[..., 1] + rgb_wb[..., 2]) / 4.0
    w = weight[..., None]
    return (1.0 - w) * rgb_wb + w * grey[..., None]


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
                 exposure_gain: float = 1.0, clip_before_demosaic: bool = True) -> np.ndarray:
    """Raw ``H x W`` mosaic (DN) -> ``H x W x 3`` uint8 sRGB.

    ``exposure_gain`` multiplies the linear image before the transfer curve (1: the raw
    exposure as metered, mid-grey near 18 % of the range). ``clip_before_demosaic``: white
    balance and clip the mosaic to the white-balanced white, then demosaic (default:
    neutral clipped highlights); ``False``: the earlier rendition (demosaic, then white
    balance and clip), kept for before / after comparisons.
    """
    cfa = normalise_raw(mosaic, black_level, white_level)
    gains = white_balance_gains(as_shot_neutral)
    white = float(gains.min())
    if clip_before_demosaic:
        level = highlight_clip_level(as_shot_neutral, exposure_gain)
        balanced = clip_highlights(white_balance_cfa(cfa, cfa_pattern, as_shot_neutral), level)
        rgb = np.clip(demosaic(balanced, cfa_pattern), 0.0, level)
        rgb = suppress_highlight_chroma(rgb, clipped_neighbourhood(balanced, level))
        rgb = np.clip(rgb, 0.0, level) / white
    else:
        rgb = demosaic(np.clip(cfa, 0.0, 1.0), cfa_pattern)
        rgb = np.clip(rgb * gains, 0.0, 1.0)
    out = rgb @ camera_to_srgb_matrix(color_matrix, as_shot_neutral).T
    out = srgb_encode(out * exposure_gain)
    return np.round(out * 255.0).astype(np.uint8)
