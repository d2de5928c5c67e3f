"""Daylight and night-sky models in physical units (pure numpy, no Mitsuba).

Everything here returns radiance or irradiance in :data:`synth.units.RADIANCE_UNIT`
(W m^-2 sr^-1 nm^-1 averaged over each band, R G B order) and illuminance in lux, so the
renderer can feed it to Mitsuba unchanged and the sensor model can turn it into photons.

World frame: ``y`` is up, the street runs along ``z``. Azimuth is measured from ``+z``
towards ``+x``. A direction with elevation ``h`` and azimuth ``a`` is
``(cos h sin a, sin h, cos h cos a)``.

Models (all well known, kept short on purpose):

- **Sun** (:func:`sun_irradiance`): extraterrestrial band irradiance attenuated by
  Rayleigh and aerosol optical depth (Angstrom law, ``beta`` from turbidity) along the
  Kasten-Young air mass. Noon sun at 60 deg elevation gives ~95 klux on a plane facing it.
- **Sky luminance distribution**: the CIE standard general sky (Kittler et al.), types 12
  (clear) and 1 (overcast); the absolute level is set by the diffuse horizontal
  illuminance (IES/CIE approximations: clear ``0.8 + 15.5 sqrt(sin h)`` klux, overcast
  a sampled value), so the horizontal illuminance of every sky is known exactly.
- **Twilight** (sun below the horizon, down to -6 deg): clear-sky distribution with the
  glow at the horizon, illuminance falling log-linearly from 800 lux at 0 deg to ~3 lux
  at -6 deg (civil twilight).
- **Night**: a dim, uniform-ish urban sky glow (given as a zenith luminance in cd/m^2).

>>> e = sun_irradiance(60.0, turbidity=3.0)
>>> 80e3 < float(illuminance_lux(e)) < 110e3
True
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .clouds import cloudy_relative_sky
from ..units import K_LUMINANCE, REC709_LUMA, luminance_cd_m2

# Mean extraterrestrial solar spectral irradiance per band (W m^-2 nm^-1), R G B
# (600-700, 500-600, 400-500 nm), from the ASTM E-490 AM0 spectrum.
SOLAR_AM0_W_M2_NM = (1.60, 1.86, 1.95)
# Rayleigh optical depth at the band centres (650, 550, 450 nm), sea level.
RAYLEIGH_TAU = (0.0500, 0.0987, 0.2240)
BAND_CENTRES_UM = (0.65, 0.55, 0.45)
ANGSTROM_ALPHA = 1.3

# CIE standard general sky parameters (a, b, c, d, e).
CIE_SKY_TYPES = {
    "clear": (-1.0, -0.32, 10.0, -3.0, 0.45),  # type 12, clear and unpolluted
    "overcast": (4.0, -0.70, 0.0, -1.0, 0.0),  # type 1, CIE traditional overcast
}
TWILIGHT_LUX_AT_HORIZON = 800.0
TWILIGHT_LUX_AT_MINUS6 = 3.0


def direction(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit vector (y up) pointing at elevation / azimuth (azimuth from +z towards +x).

    >>> np.round(direction(90.0, 0.0), 6).tolist()
    [0.0, 1.0, 0.0]
    """
    h = math.radians(elevation_deg)
    a = math.radians(azimuth_deg)
    return np.array([math.cos(h) * math.sin(a), math.sin(h), math.cos(h) * math.cos(a)])


def illuminance_lux(irradiance_rgb) -> float:
    """Illuminance (lux) of a band-averaged RGB irradiance (W m^-2 nm^-1).

    Same constant as :func:`synth.units.luminance_cd_m2` (a flat 1 W m^-2 nm^-1 is
    ~73 klux).
    """
    return float(luminance_cd_m2(np.asarray(irradiance_rgb, dtype=np.float64)))


def air_mass(elevation_deg: float) -> float:
    """Kasten-Young relative optical air mass (1 at the zenith, ~38 at the horizon)."""
    h = max(float(elevation_deg), 0.0)
    return 1.0 / (math.sin(math.radians(h)) + 0.50572 * (h + 6.07995) ** -1.6364)


def aerosol_beta(turbidity: float) -> float:
    """Angstrom turbidity coefficient from a Linke-like turbidity in [1.5, 8]."""
    return max(0.0, 0.04 * (float(turbidity) - 1.0))


def sun_irradiance(elevation_deg: float, turbidity: float = 3.0) -> np.ndarray:
    """Direct-normal solar irradiance per band (W m^-2 nm^-1, R G B) at the ground.

    Zero when the sun is below the horizon. Low suns turn red (the blue band is
    attenuated most), as at dusk.
    """
    if elevation_deg <= 0.0:
        return np.zeros(3)
    m = air_mass(elevation_deg)
    beta = aerosol_beta(turbidity)
    out = []
    for e0, tau_r, lam in zip(SOLAR_AM0_W_M2_NM, RAYLEIGH_TAU, BAND_CENTRES_UM):
        tau = tau_r + beta * lam ** -ANGSTROM_ALPHA
        out.append(e0 * math.exp(-tau * m))
    return np.asarray(out)


def clear_sky_diffuse_lux(elevation_deg: float, turbidity: float = 3.0) -> float:
    """Diffuse horizontal illuminance of a clear (or twilight) sky, lux.

    Above the horizon: ``(0.8 + 15.5 sqrt(sin h))`` klux (IES clear sky), scaled up a
    little with turbidity (hazier skies are brighter). Below: civil twilight, log-linear
    from the 0 deg value (~800 lux) to 3 lux at -6 deg (clamped below -8 deg).

    >>> round(clear_sky_diffuse_lux(-6.0))
    3
    """
    h = float(elevation_deg)
    haze = 0.8 + 0.1 * (float(turbidity) - 2.0)
    if h >= 0.0:
        return 1000.0 * (0.8 + 15.5 * math.sqrt(math.sin(math.radians(h)))) * haze
    frac = min(-h, 8.0) / 6.0
    at_horizon = TWILIGHT_LUX_AT_HORIZON * haze
    return at_horizon * (TWILIGHT_LUX_AT_MINUS6 / at_horizon) ** frac


def cie_relative_luminance(dirs: np.ndarray, sun_dir: np.ndarray, sky_type: str) -> np.ndarray:
    """CIE general sky relative luminance for unit directions ``dirs`` (N x 3, y up).

    Directions below the horizon get 0. The sun direction may be below the horizon (its
    glow is then computed as if at the horizon).
    """
    a, b, c, d, e = CIE_SKY_TYPES[sky_type]
    dirs = np.asarray(dirs, dtype=np.float64)
    cos_z = np.clip(dirs[..., 1], 1e-3, 1.0)
    sun = np.asarray(sun_dir, dtype=np.float64).copy()
    if sun[1] < 0.0:  # glow sits at the horizon for a set sun
        sun[1] = 0.0
        sun /= max(np.linalg.norm(sun), 1e-9)
    cos_g = np.clip(dirs @ sun, -1.0, 1.0)
    gamma = np.arccos(cos_g)
    grad = 1.0 + a * np.exp(b / cos_z)
    indic = 1.0 + c * (np.exp(d * gamma) - math.exp(d * math.pi / 2.0)) + e * cos_g ** 2
    lum = np.maximum(grad * indic, 0.0)
    return np.where(dirs[..., 1] > 0.0, lum, 0.0)


def sky_chroma(dirs: np.ndarray, sun_dir: np.ndarray, kind: str) -> np.ndarray:
    """Relative RGB colour of the sky (luma 1) per direction: blue zenith, paler horizon,
    warm near a low sun; neutral for overcast; sodium-orange glow for night."""
    dirs = np.asarray(dirs, dtype=np.float64)
    n = dirs.shape[:-1]
    if kind == "overcast":
        col = np.broadcast_to(np.array([0.94, 1.0, 1.06]), n + (3,)).copy()
    elif kind == "night":
        col = np.broadcast_to(np.array([1.25, 0.95, 0.65]), n + (3,)).copy()
    else:
        alt = np.clip(dirs[..., 1], 0.0, 1.0)[..., None]
        zenith = np.array([0.42, 0.62, 1.0])
        horizon = np.array([0.82, 0.90, 1.0])
        w = np.sqrt(alt)
        col = horizon * (1.0 - w) + zenith * w
        sun = np.asarray(sun_dir, dtype=np.float64)
        low = float(np.clip(1.0 - max(sun[1], 0.0) / 0.35, 0.0, 1.0))  # 1 near sunset
        near_sun = np.clip(dirs @ sun, 0.0, 1.0)[..., None] ** 4
        warm = np.array([1.0, 0.62, 0.32])
        mix = np.clip(near_sun * (0.35 + 0.65 * low) + low * 0.45 * (1.0 - alt), 0.0, 1.0)
        col = col * (1.0 - mix) + warm * mix
    luma = col @ np.asarray(REC709_LUMA)
    return col / luma[..., None]


def latlong_directions(height: int, width: int) -> np.ndarray:
    """Directions of the texel centres of a Mitsuba ``envmap`` lat-long bitmap (H x W x 3).

    Mitsuba's convention (checked on 3.9.1): ``u = atan2(x, -z) / 2pi``,
    ``v = acos(y) / pi``, row 0 at the zenith.
    """
    v = (np.arange(height) + 0.5) / height
    u = (np.arange(width) + 0.5) / width
    theta = v[:, None] * math.pi
    phi = u[None, :] * 2.0 * math.pi
    x = np.sin(theta) * np.sin(phi)
    y = np.cos(theta) * np.ones_like(phi)
    z = -np.sin(theta) * np.cos(phi)
    return np.stack([x, y, z], axis=-1)


def horizontal_illuminance_of_latlong(bitmap: np.ndarray) -> float:
    """Illuminance (lux) on an upward-facing plane lit by a lat-long radiance bitmap."""
    h, w, _ = bitmap.shape
    theta = (np.arange(h) + 0.5) / h * math.pi
    cos_t = np.cos(theta)
    d_omega = (math.pi / h) * (2.0 * math.pi / w) * np.sin(theta)  # per texel
    weight = np.where(cos_t > 0.0, cos_t, 0.0) * d_omega  # per row
    e_rgb = np.tensordot(weight, bitmap.sum(axis=1), axes=(0, 0))
    return illuminance_lux(e_rgb)


def sky_bitmap(
    kind: str,
    sun_elevation_deg: float,
    sun_azimuth_deg: float,
    horizontal_illuminance_lux_: float,
    ground_albedo: float = 0.12,
    height: int = 64,
    width: int = 128,
    clouds: Mapping | None = None,
) -> np.ndarray:
    """Lat-long radiance bitmap (H x W x 3 float32, RADIANCE_UNIT) of a sky.

    ``kind``: ``"clear"``, ``"overcast"`` or ``"night"``. The sky is scaled so that the
    illuminance it alone puts on a horizontal plane equals ``horizontal_illuminance_lux_``
    (exactly, for this bitmap). The lower hemisphere holds a dim ground of the given
    albedo (it is hidden by the street's ground plane in practice). ``clouds``
    (``{"seed", "cover"}``, :mod:`synth.scene.clouds`) adds a cloud layer before the
    scaling, so a cloudy sky has the same horizontal illuminance.

    >>> bm = sky_bitmap("clear", 45.0, 30.0, 12000.0)
    >>> round(horizontal_illuminance_of_latlong(bm))
    12000
    """
    if height < 4 or width < 8:
        raise ValueError("sky bitmap must be at least 8 x 4 texels")
    dirs = latlong_directions(height, width)
    sun_dir = direction(sun_elevation_deg, sun_azimuth_deg)
    if kind == "night":
        rel = 0.6 + 0.4 * np.clip(dirs[..., 1], 0.0, 1.0) ** 0.5  # brighter toward zenith
        rel = np.where(dirs[..., 1] > 0.0, rel, 0.0)
    else:
        rel = cie_relative_luminance(dirs, sun_dir, "overcast" if kind == "overcast" else "clear")
    rgb = rel[..., None] * sky_chroma(dirs, sun_dir, kind)
    if clouds is not None:
        rgb = cloudy_relative_sky(kind, rgb, dirs, sun_dir, clouds)
    e_unit = horizontal_illuminance_of_latlong(rgb.astype(np.float64))
    scale = horizontal_illuminance_lux_ / max(e_unit, 1e-30)
    rgb = rgb * scale
    # Ground (lower hemisphere): Lambertian ground lit by the sky's illuminance.
    ground_l = ground_albedo * horizontal_illuminance_lux_ / math.pi  # cd/m^2
    ground_rgb = np.full(3, ground_l / K_LUMINANCE)
    below = dirs[..., 1] <= 0.0
    rgb[below] = ground_rgb
    return rgb.astype(np.float32)
