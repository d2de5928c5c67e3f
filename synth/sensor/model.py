"""Physical raw sensor model: scene radiance -> raw mosaic in DN (pure numpy, no Mitsuba).

The chain, in physical units (one call of :meth:`SensorModel.expose`):

1. scene radiance ``H x W x 3`` in :data:`synth.units.RADIANCE_UNIT` -> photon radiance
   per band (photons s^-1 m^-2 sr^-1, :func:`synth.units.photon_radiance`);
2. sensor-plane photon irradiance: ``pi / (4 N^2)`` x lens transmission x ``cos^4``
   natural fall-off (the angle of each site from the optical axis, from the focal length
   and the sensor width);
3. photons per *photosite* over the exposure: x pixel area (pitch^2) x exposure time;
4. mean electrons of each photosite's *own* CFA channel: ``sum_b QE[c, b] photons_b``
   (the profile's colour response: effective quantum efficiency of camera channel ``c``
   in scene band ``b``), times the fixed pixel response non-uniformity (PRNU), plus the
   dark signal (dark current x exposure time);
5. Poisson shot noise (light and dark electrons) -> full-well clip -> dark signal
   non-uniformity (DSNU, a fixed offset) -> read noise before the amplifier (electrons,
   plus optional temporal row noise);
6. gain from ISO (``K(ISO) = K_base ISO / ISO_base`` DN per electron) -> read noise after
   the amplifier (fixed in DN, so its input-referred share falls as ISO rises) -> black
   level -> ADC quantisation (round, clip to ``0 .. 2^bits - 1``) -> white-level clip,
   all per photosite.

**One output site** is the mean of the digitised photosites of its colour inside its
footprint on the sensor (:mod:`synth.sensor.photosites`): with the default ``area`` model an
output ``W x H`` mosaic of a ``Wp x Hp`` profile gives each site ``(Wp / W) x (Hp / H)``
photosites of footprint, of which its colour's share (R, B a quarter, G a half) is
averaged, as PASCAL RAW's 10x down-sampling does; the ``single`` model (one photosite per
output site) is what a full-resolution crop would show. Means are stored in units of
``1 / RawFrame.dn_scale`` DN, without re-quantising to whole DN.

Steps 4-6 are :meth:`SensorModel.photons_to_raw`, which ``synth flatfield`` drives with a
uniform photon field (EMVA 1288: no lens). All temporal noise comes from the numpy
``Generator`` the caller passes; the fixed patterns (PRNU, DSNU) are the sensor's own,
drawn from the profile's ``fixed_pattern_seed`` and the frame shape, so every frame of one
sensor shares them, as on a real camera.

Profiles are data (``scenes/sensors/NAME.yaml``): every number carries its source;
values that could not be sourced say ``assumption`` (see :attr:`SensorProfile.assumptions`).
Loading and validating them is :mod:`synth.sensor.profiles` (its names are importable from here).

>>> import numpy as np
>>> model = SensorModel(load_profile("nikon-d3200"))
>>> radiance = np.full((4, 6, 3), 0.05)
>>> frame = model.expose(radiance, CameraSettings(100, 0.01, 8.0, 35.0), np.random.default_rng(0))
>>> frame.mosaic.shape, frame.mosaic.dtype.name, frame.cfa_pattern
((4, 6), 'uint16', 'RGGB')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from rawsight_format.camera import CameraSettings  # noqa: F401  (the shared camera type)

from .. import units
from ..errors import InputError
from .photosites import row_noise_variance_e2
from .profiles import (  # noqa: F401
    CFA_PATTERNS,
    CHANNEL_INDEX,
    REC709_TO_XYZ,
    SENSORS_DIR,
    CFAPattern,
    SensorProfile,
    available_profiles,
    colour_response_from_matrix,
    load_profile,
)

if TYPE_CHECKING:
    from .photosites import Photosites

#: ISO 12232 saturation-based speed: ``S = 78 / H_sat`` (H_sat in lux seconds).
ISO12232_SATURATION_CONSTANT = 78.0


def cfa_channels(pattern: str) -> np.ndarray:
    """The 2 x 2 channel indices (0 R, 1 G, 2 B) of a CFA pattern in reading order.

    >>> cfa_channels("GRBG").tolist()
    [[1, 0], [2, 1]]
    """
    if pattern not in CFA_PATTERNS:
        raise InputError(f"unknown CFA pattern {pattern!r}; use one of {', '.join(CFA_PATTERNS)}")
    return np.array([[CHANNEL_INDEX[pattern[0]], CHANNEL_INDEX[pattern[1]]],
                     [CHANNEL_INDEX[pattern[2]], CHANNEL_INDEX[pattern[3]]]])


def cfa_channel_map(pattern: str, height: int, width: int) -> np.ndarray:
    """``H x W`` channel index (0 R, 1 G, 2 B) of every site of a mosaic."""
    ch = cfa_channels(pattern)
    return np.tile(ch, ((height + 1) // 2, (width + 1) // 2))[:height, :width]


@dataclass
class RawFrame:
    """A simulated raw capture: the mosaic and what a DNG needs to describe it.

    ``mosaic``: ``H x W`` uint16 in stored units, ``dn_scale`` per DN (1 for single
    photosites; ``2^(16 - adc_bits)`` for means of several, which keep fractions of a DN),
    black level included; ``black_level`` and ``white_level`` are in the same stored units.
    ``cfa_pattern`` gives the colours of its top-left 2 x 2 sites.
    """

    mosaic: np.ndarray
    cfa_pattern: str
    black_level: int
    white_level: int
    iso: float
    exposure_time_s: float
    gain_dn_per_e: float
    stats: dict[str, float] = field(default_factory=dict)
    dn_scale: int = 1
    photosites: Any = None

    def mosaic_dn(self) -> np.ndarray:
        """The mosaic in DN (float64), black level included."""
        return self.mosaic.astype(np.float64) / self.dn_scale


#: Variance (DN^2) of rounding one photosite's value to whole DN.
QUANTISATION_VARIANCE_DN2 = 1.0 / 12.0


@dataclass(frozen=True)
class SiteNoise:
    """The model's analytic temporal noise of one output site, per CFA colour R, G, B.

    A site is the mean of ``counts[c]`` photosites of gain ``gain_dn_per_e`` (K, DN per
    electron), stored with ``dn_scale`` stored units per DN. Its variance in DN^2 at a mean
    signal ``x`` DN above black is ``K / n * x + dark``, with the dark variance
    ``(K^2 sigma^2 + 1/12) / n + K^2 r^2 + 1 / (12 scale^2)``: ``sigma^2``
    (``temporal_noise_e2``) the read noise before and after the amplifier and the dark shot
    noise of one photosite, ``1/12`` its rounding to DN, ``r^2`` (``row_noise_e2``) the row
    noise of the site's rows, which does not average over the photosites
    (:func:`synth.sensor.photosites.row_noise_variance_e2`), and the storage step (only when
    ``dn_scale > 1``). Clipping near 0 and white is not in this linear model.

    >>> noise = SiteNoise(2.0, 9.0, (0.0, 0.0, 0.0), (1, 2, 1), 1)
    >>> noise.site_gain_dn_per_e(), noise.dark_variance_dn2()[1]
    ((2.0, 1.0, 2.0), 18.041666666666668)
    """

    gain_dn_per_e: float
    temporal_noise_e2: float
    row_noise_e2: tuple[float, float, float]
    counts: tuple[int, int, int]
    dn_scale: int = 1

    def site_gain_dn_per_e(self) -> tuple[float, float, float]:
        """The gain of the mean of ``n`` photosites: the slope ``K / n`` of variance on mean."""
        return tuple(self.gain_dn_per_e / n for n in self.counts)

    def dark_variance_dn2(self) -> tuple[float, float, float]:
        """The variance (DN^2) of a dark site, R, G, B (the dark term above)."""
        k = self.gain_dn_per_e
        storage = 1.0 / (12.0 * self.dn_scale ** 2) if self.dn_scale > 1 else 0.0
        return tuple((k * k * self.temporal_noise_e2 + QUANTISATION_VARIANCE_DN2) / n
                     + k * k * self.row_noise_e2[c] + storage
                     for c, n in enumerate(self.counts))

    def dng_noise_profile(self, black_dn: float, white_dn: float) -> list[float]:
        """DNG 1.3 NoiseProfile (tag 51041): ``S, O`` for each CFA plane R, G, B.

        The variance above normalised to ``x = (v - black) / (white - black)``:
        ``S = K / (n (W - B))``, ``O = dark / (W - B)^2``, summed term by term (and ``sigma``
        squared from its root) in the order the files have always been written, so that the
        tags keep their bytes.
        """
        span = float(white_dn - black_dn)
        k = self.gain_dn_per_e
        sigma_e = math.sqrt(self.temporal_noise_e2)
        out: list[float] = []
        for c, n in enumerate(self.counts):
            s = k / (n * span)
            o = (k ** 2 * sigma_e ** 2 + QUANTISATION_VARIANCE_DN2) / (n * span * span)
            o += k ** 2 * self.row_noise_e2[c] / (span * span)
            if self.dn_scale > 1:
                o += 1.0 / (12.0 * self.dn_scale * self.dn_scale * span * span)
            out += [float(s), float(o)]
        return out


# --------------------------------------------------------------------------- the model


def as_photosites(value: Any):
    """An int / R,G,B counts / ``single`` -> :class:`synth.sensor.photosites.Photosites` (no area)."""
    from .photosites import parse_photosites, resolve_photosites

    spec = parse_photosites(value)
    if spec == "area":
        raise InputError("photosites_averaged 'area' needs the output size; resolve it with "
                         "synth.sensor.photosites.resolve_photosites")
    return resolve_photosites(spec, 1, 1, 1, 1)


class SensorModel:
    """The physical chain of one sensor profile. Holds the profile and the fixed patterns of
    the last frame shape it drew (a function of the profile and the shape): safe to share
    and to pickle; every frame of one shape from one model reuses them."""

    def __init__(self, profile: SensorProfile):
        self.profile = profile
        self._fixed_patterns: tuple[tuple[int, int], tuple[np.ndarray, np.ndarray]] | None = None

    # -- per-ISO quantities ----------------------------------------------------------
    def check_iso(self, iso: float) -> float:
        p = self.profile
        if isinstance(iso, bool) or not isinstance(iso, (int, float, np.integer, np.floating)) \
                or not math.isfinite(iso):
            raise InputError(f"ISO must be a number, got {iso!r}")
        if not p.iso_min * (1 - 1e-9) <= iso <= p.iso_max * (1 + 1e-9):
            raise InputError(f"ISO {iso:g} is outside the {p.name} range "
                             f"{p.iso_min:g}..{p.iso_max:g}")
        return float(iso)

    def check_exposure_time(self, t: float) -> float:
        p = self.profile
        if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)) \
                or not math.isfinite(t) or t <= 0:
            raise InputError(f"exposure_time_s must be a positive number of seconds, got {t!r}")
        if not p.exposure_time_s_min * (1 - 1e-9) <= t <= p.exposure_time_s_max * (1 + 1e-9):
            raise InputError(f"exposure time {t:g} s is outside the {p.name} range "
                             f"{p.exposure_time_s_min:g}..{p.exposure_time_s_max:g} s")
        return float(t)

    def gain_dn_per_e(self, iso: float) -> float:
        """Conversion gain K (DN per electron) at an ISO: proportional to ISO."""
        p = self.profile
        return p.gain_dn_per_e_at_base_iso * self.check_iso(iso) / p.iso_base

    def read_noise_post_dn(self) -> float:
        """Read noise after the amplifier, in DN (the same at every ISO)."""
        p = self.profile
        return p.read_noise_post_e_at_base_iso * p.gain_dn_per_e_at_base_iso

    def read_noise_e(self, iso: float, *, include_row: bool = True) -> float:
        """Input-referred temporal read noise (electrons) at an ISO.

        ``sqrt(pre^2 + row^2 + (post_dn / K(ISO))^2)``: falls towards the pre-amplifier part
        as ISO rises. Quantisation noise is not included (EMVA 1288 keeps it apart).
        """
        p = self.profile
        row = p.row_noise_e if include_row else 0.0
        post_e = self.read_noise_post_dn() / self.gain_dn_per_e(iso)
        return math.sqrt(p.read_noise_pre_e ** 2 + row ** 2 + post_e ** 2)

    def saturation_e(self, iso: float, black_level: float | None = None) -> float:
        """Electrons at which a pixel stops responding: the full well or the white level."""
        p = self.profile
        black = p.black_level_dn if black_level is None else black_level
        return min(p.full_well_e, (p.white_level_dn - black) / self.gain_dn_per_e(iso))

    def dark_noise_dn(self, iso: float, exposure_time_s: float) -> float:
        """Standard deviation (DN) of a dark pixel: temporal read, dark shot, DSNU, quantisation."""
        p = self.profile
        k = self.gain_dn_per_e(iso)
        var_e = self.read_noise_e(iso) ** 2 + p.dark_current_e_per_s * exposure_time_s + p.dsnu_e ** 2
        return math.sqrt(k * k * var_e + 1.0 / 12.0)

    def temporal_noise_e2(self, iso: float, exposure_time_s: float) -> float:
        """Temporal noise variance (e-^2) of one dark photosite without the row noise: read
        noise before and after the amplifier plus the dark current's shot noise."""
        p = self.profile
        return self.read_noise_e(iso, include_row=False) ** 2 \
            + p.dark_current_e_per_s * exposure_time_s

    def site_noise(self, iso: float, exposure_time_s: float, photosites: Photosites,
                   dn_scale: int = 1) -> SiteNoise:
        """The analytic noise of an output site that averages ``photosites`` (see
        :class:`SiteNoise`): what generate's DNG NoiseProfile and flatfield's nominal say."""
        return SiteNoise(gain_dn_per_e=self.gain_dn_per_e(iso),
                         temporal_noise_e2=self.temporal_noise_e2(iso, exposure_time_s),
                         row_noise_e2=row_noise_variance_e2(self.profile.row_noise_e,
                                                            photosites.rows),
                         counts=tuple(photosites.counts), dn_scale=int(dn_scale))

    def noise_profile(self, frame: RawFrame, exposure_time_s: float) -> list[float]:
        """The DNG NoiseProfile of a :class:`RawFrame` this model made (at its ISO and sites)."""
        noise = self.site_noise(frame.iso, exposure_time_s, frame.photosites, frame.dn_scale)
        return noise.dng_noise_profile(frame.black_level / frame.dn_scale,
                                       frame.white_level / frame.dn_scale)

    def photons_per_lux_second(self) -> np.ndarray:
        """Photons per pixel per band (R, G, B) for 1 lux s of D65 (Rec.709 white) exposure."""
        rgb = np.ones(3)
        per_m2 = units.photon_radiance(rgb) / units.luminance_cd_m2(rgb)  # photons / (m^2 lux s)
        return per_m2 * (self.profile.pixel_pitch_um * 1e-6) ** 2

    def saturation_iso(self) -> float:
        """ISO 12232 saturation-based speed of the model at its base gain.

        The exposure ``H_sat`` (lux s, D65 white light) that brings the first CFA channel
        to saturation at base ISO gives ``S = 78 / H_sat``; a consistent profile has
        ``S`` close to its base ISO (what makes sunny 16 come out right).
        """
        qe = np.asarray(self.profile.colour_response)
        e_per_lux_s = qe @ self.photons_per_lux_second()
        h_sat = self.saturation_e(self.profile.iso_base) / float(e_per_lux_s.max())
        return ISO12232_SATURATION_CONSTANT / h_sat

    # -- optics -------------------------------------------------------------------------
    def photons_per_site(self, radiance: np.ndarray, camera: CameraSettings, *,
                         sensor_width_mm: float | None = None, vignetting: bool = True,
                         where: str = "radiance") -> np.ndarray:
        """Mean photons per site and band over the exposure, ``H x W x 3`` float64.

        ``radiance``: ``H x W x 3`` in :data:`synth.units.RADIANCE_UNIT` (R, G, B bands).
        Sensor-plane irradiance ``E = L pi T / (4 N^2) cos^4(theta)`` (distant scene, no
        magnification term), ``theta`` the angle of the site from the optical axis for a
        frame ``sensor_width_mm`` wide (default: the profile's full sensor width).
        """
        radiance = np.asarray(radiance)
        if radiance.ndim != 3 or radiance.shape[2] != 3:
            raise InputError(f"{where}: radiance must be H x W x 3, got shape {radiance.shape}")
        if not np.isfinite(radiance).all():
            raise InputError(f"{where}: radiance holds NaN or infinite values")
        if (radiance < 0).any():
            raise InputError(f"{where}: radiance holds negative values")
        p = self.profile
        h, w = radiance.shape[:2]
        factor = (math.pi / (4.0 * camera.f_number ** 2)) * p.lens_transmission
        factor *= (p.pixel_pitch_um * 1e-6) ** 2 * camera.exposure_time_s
        photons = units.photon_radiance(radiance) * factor
        if vignetting:
            photons *= self.cos4_falloff(h, w, camera.focal_length_mm, sensor_width_mm)[..., None]
        return photons

    def cos4_falloff(self, height: int, width: int, focal_length_mm: float,
                     sensor_width_mm: float | None = None) -> np.ndarray:
        """``H x W`` natural vignetting ``cos^4(theta)`` of a frame ``sensor_width_mm`` wide."""
        sw = self.profile.sensor_width_mm if sensor_width_mm is None else float(sensor_width_mm)
        pitch_mm = sw / width
        x = (np.arange(width) + 0.5 - width / 2.0) * pitch_mm
        y = (np.arange(height) + 0.5 - height / 2.0) * pitch_mm
        r2 = x[None, :] ** 2 + y[:, None] ** 2
        f2 = float(focal_length_mm) ** 2
        return (f2 / (f2 + r2)) ** 2

    # -- fixed patterns -------------------------------------------------------------------
    def fixed_patterns(self, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        """PRNU gain (``1 + N(0, prnu)``) and DSNU offset (electrons), both ``H x W``.

        Drawn from the profile's ``fixed_pattern_seed`` and the frame shape only: the same
        sensor gives the same pattern in every frame (drawn once per shape and model, and
        returned read-only).
        """
        shape = (int(height), int(width))
        if self._fixed_patterns is not None and self._fixed_patterns[0] == shape:
            return self._fixed_patterns[1]
        p = self.profile
        rng = np.random.default_rng([p.fixed_pattern_seed, height, width])
        prnu = np.clip(1.0 + p.prnu_fraction * rng.standard_normal(shape), 0.0, None)
        dsnu = p.dsnu_e * rng.standard_normal(shape)
        prnu.flags.writeable = False
        dsnu.flags.writeable = False
        self._fixed_patterns = (shape, (prnu, dsnu))
        return prnu, dsnu

    # -- electrons -> DN -------------------------------------------------------------------
    def photons_to_raw(self, photons: np.ndarray, iso: float, exposure_time_s: float,
                       rng: np.random.Generator, *, cfa_pattern: str | None = None,
                       black_level: int | None = None,
                       photosites_averaged: int | Sequence[int] | Photosites = 1) -> RawFrame:
        """Steps 4-6 of the chain: photons per photosite and band -> raw mosaic.

        Args:
            photons: ``H x W x 3`` mean photons per *photosite* in each band over the
                exposure (H and W even), one row per output site.
            iso, exposure_time_s: the capture's settings (checked against the profile).
            rng: the numpy Generator of all temporal noise.
            cfa_pattern: the readout phase of the mosaic; default the profile's pattern.
            black_level: DN offset added before quantisation; default the profile's. A
                larger one (a pedestal) keeps the dark noise from clipping at 0.
            photosites_averaged: each output site is the mean of this many digitised
                same-colour photosites (:class:`synth.sensor.photosites.Photosites`, an int, or
                one per channel R, G, B); see :mod:`synth.sensor.photosites` for the statistics.
                The mosaic is stored in units of ``1 / frame.dn_scale`` DN.
        """
        from .photosites import Digitiser, Photosites, mean_of_photosites, row_noise_e

        p = self.profile
        iso = self.check_iso(iso)
        if isinstance(exposure_time_s, bool) or not isinstance(exposure_time_s, (int, float)) \
                or not math.isfinite(exposure_time_s) or exposure_time_s <= 0:
            raise InputError(f"exposure_time_s must be a positive number, got {exposure_time_s!r}")
        photons = np.asarray(photons, dtype=np.float64)
        if photons.ndim != 3 or photons.shape[2] != 3:
            raise InputError(f"photons must be H x W x 3, got shape {photons.shape}")
        h, w = photons.shape[:2]
        if h % 2 or w % 2 or h == 0 or w == 0:
            raise InputError(f"a raw mosaic needs even, non-zero sides, got {h} x {w}")
        if not np.isfinite(photons).all() or (photons < 0).any():
            raise InputError("photons must be finite and non-negative")
        pattern = p.cfa_pattern if cfa_pattern is None else cfa_pattern
        channels = cfa_channels(pattern)
        black = p.black_level_dn if black_level is None else int(black_level)
        if not 0 <= black < p.white_level_dn:
            raise InputError(f"black level {black} must be in 0..{p.white_level_dn - 1}")
        sites = photosites_averaged if isinstance(photosites_averaged, Photosites) \
            else as_photosites(photosites_averaged)

        qe = np.asarray(p.colour_response)
        prnu, dsnu = self.fixed_patterns(h, w)
        k = self.gain_dn_per_e(iso)
        digitiser = Digitiser(gain_dn_per_e=k, read_noise_pre_e=p.read_noise_pre_e,
                              read_noise_post_dn=self.read_noise_post_dn(), black_dn=black,
                              adc_max_dn=2 ** p.adc_bits - 1, white_dn=p.white_level_dn,
                              full_well_e=p.full_well_e)
        dark_e = p.dark_current_e_per_s * exposure_time_s
        rows_r, rows_b = (row_noise_e(rng, h, sites.rows, p.row_noise_e) if p.row_noise_e > 0
                          else (np.zeros(h), np.zeros(h)))
        row_by_channel = (rows_r, 0.5 * (rows_r + rows_b), rows_b)
        dn = np.empty((h, w))
        signal_sum = 0.0
        for dy in (0, 1):
            for dx in (0, 1):
                c = int(channels[dy, dx])
                n = int(sites.counts[c])
                # The mean of n photosites averages n independent fixed-pattern values too.
                signal = (photons[dy::2, dx::2, :] @ qe[c]) * (1.0 + (prnu[dy::2, dx::2] - 1.0)
                                                                / math.sqrt(n))
                signal_sum += float(signal.sum())
                offset = dsnu[dy::2, dx::2] / math.sqrt(n) + row_by_channel[c][dy::2, None]
                dn[dy::2, dx::2] = mean_of_photosites(signal + dark_e, offset, n, digitiser, rng)
        scale = sites.storage_scale(p.adc_bits)
        mosaic = np.floor(dn * scale + 0.5).astype(np.uint16)
        stats = {
            "mean_signal_e": signal_sum / (h * w),
            "saturated_fraction": float((dn >= p.white_level_dn - 0.5 / scale).mean()),
        }
        return RawFrame(mosaic=mosaic, cfa_pattern=pattern, black_level=black * scale,
                        white_level=p.white_level_dn * scale, iso=iso,
                        exposure_time_s=float(exposure_time_s), gain_dn_per_e=k, stats=stats,
                        dn_scale=scale, photosites=sites)

    def expose(self, radiance: np.ndarray, camera: CameraSettings, rng: np.random.Generator, *,
               cfa_pattern: str | None = None, sensor_width_mm: float | None = None,
               vignetting: bool = True, black_level: int | None = None,
               photosites_averaged: int | Sequence[int] | Photosites = 1,
               where: str = "radiance") -> RawFrame:
        """The whole chain: ``H x W x 3`` radiance + camera settings -> :class:`RawFrame`."""
        self.check_iso(camera.iso)
        self.check_exposure_time(camera.exposure_time_s)
        photons = self.photons_per_site(radiance, camera, sensor_width_mm=sensor_width_mm,
                                        vignetting=vignetting, where=where)
        return self.photons_to_raw(photons, camera.iso, camera.exposure_time_s, rng,
                                   cfa_pattern=cfa_pattern, black_level=black_level,
                                   photosites_averaged=photosites_averaged)
