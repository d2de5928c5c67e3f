"""Physical units of the radiance the renderer writes and the sensor model reads.

``radiance.exr`` (and :class:`synth.render.renderer.RenderResult.radiance`) holds, per pixel and
channel, **spectral radiance in W m^-2 sr^-1 nm^-1, averaged over the channel's band**
(Mitsuba's RGB-mode convention: an emitter of RGB value 1 is, roughly, a flat spectrum of
1 W m^-2 sr^-1 nm^-1). The bands are B 400-500 nm, G 500-600 nm, R 600-700 nm, in linear
Rec.709 primaries.

Luminance: an RGB radiance with Rec.709 luminance ``Y = 0.2126 R + 0.7152 G + 0.0722 B``
has ``L_v = K_LUMINANCE * Y`` cd/m^2, with ``K_LUMINANCE = 683 lm/W * 106.86 nm`` (the
integral of the CIE 1931 photopic luminous efficiency V(lambda) over wavelength): a flat
spectrum of 1 W m^-2 sr^-1 nm^-1 is about 73,000 cd/m^2.
"""

from __future__ import annotations

import numpy as np

RADIANCE_UNIT = "W m^-2 sr^-1 nm^-1 (spectral radiance averaged over each channel's band)"
LUMINOUS_EFFICACY_LM_PER_W = 683.0
V_LAMBDA_INTEGRAL_NM = 106.857  # integral of CIE 1931 V(lambda) d(lambda), nm
K_LUMINANCE = LUMINOUS_EFFICACY_LM_PER_W * V_LAMBDA_INTEGRAL_NM  # cd/m^2 per unit Y
REC709_LUMA = (0.2126, 0.7152, 0.0722)
#: Channel bands (nm) and their centre wavelengths, in R, G, B order.
BANDS_NM = ((600.0, 700.0), (500.0, 600.0), (400.0, 500.0))
BAND_CENTRES_NM = (650.0, 550.0, 450.0)
BAND_WIDTH_NM = 100.0
PLANCK_J_S = 6.62607015e-34
LIGHT_SPEED_M_S = 2.99792458e8


def luminance_cd_m2(rgb: np.ndarray) -> np.ndarray:
    """Luminance (cd/m^2) of ``... x 3`` RGB radiance in :data:`RADIANCE_UNIT`.

    >>> round(float(luminance_cd_m2(np.ones(3))))
    72983
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    return K_LUMINANCE * (rgb @ np.asarray(REC709_LUMA))


def radiance_from_luminance(luminance_cd_m2_: float, chroma=(1.0, 1.0, 1.0)) -> np.ndarray:
    """RGB radiance (:data:`RADIANCE_UNIT`) of a given luminance and relative colour.

    >>> float(luminance_cd_m2(radiance_from_luminance(1000.0))) == 1000.0
    True
    """
    c = np.asarray(chroma, dtype=np.float64)
    y = float(c @ np.asarray(REC709_LUMA))
    return c * (luminance_cd_m2_ / (K_LUMINANCE * y))


def photon_radiance(rgb: np.ndarray) -> np.ndarray:
    """Photon radiance per band, photons s^-1 m^-2 sr^-1, of ``... x 3`` RGB radiance.

    Each band's power (value x 100 nm) is divided by the photon energy at its centre
    wavelength.
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    energy_j = PLANCK_J_S * LIGHT_SPEED_M_S / (np.asarray(BAND_CENTRES_NM) * 1e-9)
    return rgb * BAND_WIDTH_NM / energy_j
