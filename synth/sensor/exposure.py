"""Exposure rules that match real cameras: metering, a program line, fixed and sampled modes.

Metering follows the reflected-light meter equation of ISO 2720,
``N^2 / t = L S / K`` with ``K = 12.5 cd s m^-2``: a scene of (weighted mean) luminance
``L`` cd/m^2 at ISO ``S`` is exposed with F-number ``N`` and time ``t`` seconds. In APEX
terms ``EV = log2(N^2 / t) = log2(L S / K)``. "Sunny 16" (ISO 100, f/16, 1/100 s) meters
``L = 12.5 * 256 * 100 / 100 = 3200 cd/m^2``, the luminance of a mid-grey card in bright
sun, and :class:`synth.sensor.model.SensorModel` (ISO 12232 saturation-calibrated profiles)
puts that card at ~16-22 % of the raw range above black.

The top-level ``exposure`` section of a scene config chooses the mode
(:func:`parse_exposure_config` validates it; the scene loader passes it through):

``auto`` (default)
    Meter the scene, then choose F-number, exposure time and ISO along a program line
    within the profile's limits, like a camera's P mode with auto-ISO: from the widest
    aperture the aperture and the shutter share every stop of extra light; below the
    hand-holdable time (``1 / (35 mm equivalent focal length)``) ISO rises up to
    ``auto_iso_max``, then the shutter slows down to the profile's longest time. A
    sampled exposure compensation and program shift per item give the spread of settings
    real photos have. Settings are rounded to the 1/3-stop values cameras record.
    The settings must be known before the real render (F-number and time change depth
    of field and motion blur, ``Scene.with_camera``), so the meter reads either
    ``metering: incident`` (default): an incident-light reading of the scene's lighting
    summary (horizontal illuminance of sun and sky, plus the street-lamp illuminance when
    lamps are on), ``N^2 / t = E S / C`` with ``C = 250 lx s`` (ISO 2720); free and
    deterministic; or ``average`` / ``centre_weighted``: a reflected-light reading of a
    cheap pre-render (``metering_render``: tiny, few samples per pixel), like a camera's
    through-the-lens meter (sees the sky, headlights, dark cars) at the cost of one more
    (small) render per item.
``fixed``
    ``iso``, ``exposure_time_s``, ``f_number`` as given (each optional: the scene's own
    camera value, base ISO); checked against the profile.
``sampled``
    Each of ``iso``, ``exposure_time_s``, ``f_number`` a number or a distribution:
    ``{uniform: [a, b]}``, ``{log_uniform: [a, b]}``, ``{choice: [a, b, ...]}``.

>>> round(ev100_from_luminance(3200.0), 3)
14.644
>>> round(exposure_value(16.0, 0.01), 3)
14.644
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from rawsight_format.camera import is_camera_value, parse_camera_value

from .. import units
from ..errors import InputError

METER_CALIBRATION_K = 12.5  # ISO 2720 reflected-light meter constant, cd s m^-2
INCIDENT_CALIBRATION_C = 250.0  # ISO 2720 incident-light meter constant (flat receptor), lx s
ExposureMode = Literal["auto", "fixed", "sampled"]
MeteringMode = Literal["incident", "average", "centre_weighted"]
FULL_FRAME_DIAGONAL_MM = 43.27

#: The nominal 1/3-stop values cameras show and write to EXIF.
SHUTTER_THIRDS_S = tuple([
    1 / 8000, 1 / 6400, 1 / 5000, 1 / 4000, 1 / 3200, 1 / 2500, 1 / 2000, 1 / 1600, 1 / 1250,
    1 / 1000, 1 / 800, 1 / 640, 1 / 500, 1 / 400, 1 / 320, 1 / 250, 1 / 200, 1 / 160, 1 / 125,
    1 / 100, 1 / 80, 1 / 60, 1 / 50, 1 / 40, 1 / 30, 1 / 25, 1 / 20, 1 / 15, 1 / 13, 1 / 10,
    1 / 8, 1 / 6, 1 / 5, 1 / 4, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.3, 1.6, 2.0, 2.5, 3.0, 4.0,
    5.0, 6.0, 8.0, 10.0, 13.0, 15.0, 20.0, 25.0, 30.0])
F_NUMBER_THIRDS = (1.0, 1.1, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.5, 2.8, 3.2, 3.5, 4.0, 4.5, 5.0,
                   5.6, 6.3, 7.1, 8.0, 9.0, 10.0, 11.0, 13.0, 14.0, 16.0, 18.0, 20.0, 22.0,
                   25.0, 29.0, 32.0, 36.0, 40.0, 45.0)
ISO_THIRDS = (50, 64, 80, 100, 125, 160, 200, 250, 320, 400, 500, 640, 800, 1000, 1250, 1600,
              2000, 2500, 3200, 4000, 5000, 6400, 8000, 10000, 12800, 16000, 20000, 25600)


def ev100_from_luminance(luminance_cd_m2: float, k: float = METER_CALIBRATION_K) -> float:
    """Exposure value at ISO 100 that a reflected-light meter gives for a luminance."""
    if not luminance_cd_m2 > 0:
        raise InputError(f"metered luminance must be positive, got {luminance_cd_m2!r} cd/m^2")
    return math.log2(luminance_cd_m2 * 100.0 / k)


def incident_equivalent_luminance(illuminance_lux: float, k: float = METER_CALIBRATION_K,
                                  c: float = INCIDENT_CALIBRATION_C) -> float:
    """The luminance a reflected-light meter would need to give the incident reading.

    ``N^2 / t = E S / C = L S / K``, so ``L = E K / C`` (a mid-grey subject in ``E`` lux).

    >>> round(incident_equivalent_luminance(100000.0))
    5000
    """
    if not illuminance_lux > 0:
        raise InputError(f"incident metering needs a positive illuminance, got {illuminance_lux!r} lux")
    return illuminance_lux * k / c


def scene_illuminance_lux(scene) -> float:
    """Incident reading of a :class:`synth.scene.Scene`: sun + sky, plus lamps when on."""
    lt = scene.lighting
    e = float(lt.illuminance_lux)
    if getattr(lt, "lamps_on", False) and lt.lamp_illuminance_lux:
        e += float(lt.lamp_illuminance_lux)
    return max(e, 1e-4)


def exposure_value(f_number: float, exposure_time_s: float) -> float:
    """APEX exposure value ``log2(N^2 / t)`` of an F-number and an exposure time."""
    return math.log2(f_number ** 2 / exposure_time_s)


def meter_luminance(radiance: np.ndarray, mode: MeteringMode = "centre_weighted") -> float:
    """The luminance (cd/m^2) a camera meter reads from ``H x W x 3`` radiance.

    ``average``: the mean luminance. ``centre_weighted``: a weighted mean, the weight a
    Gaussian of 1/4 the short side around the centre over a floor of 1/4 (roughly the
    60-75 % centre share of camera centre-weighted metering).
    """
    lum = units.luminance_cd_m2(np.asarray(radiance, dtype=np.float64))
    if lum.ndim != 2 or lum.size == 0 or not np.isfinite(lum).all():
        raise InputError("metering needs a finite H x W x 3 radiance image")
    if mode == "average":
        return float(lum.mean())
    if mode != "centre_weighted":
        raise InputError(f"unknown metering mode {mode!r}; use average or centre_weighted")
    h, w = lum.shape
    y = (np.arange(h) + 0.5 - h / 2)[:, None]
    x = (np.arange(w) + 0.5 - w / 2)[None, :]
    sigma = 0.25 * min(h, w)
    weight = 0.25 + np.exp(-(x * x + y * y) / (2 * sigma * sigma))
    return float((lum * weight).sum() / weight.sum())


def nearest_stop_value(value: float, series: Sequence[float], lo: float, hi: float) -> float:
    """The nominal 1/3-stop value nearest ``value`` (in stops) within ``[lo, hi]``.

    Falls back to ``value`` clamped to the range when no nominal value lies inside it.

    >>> nearest_stop_value(0.0079, SHUTTER_THIRDS_S, 1 / 4000, 30) == 1 / 125
    True
    """
    tol = 1e-9
    inside = [s for s in series if lo * (1 - tol) <= s <= hi * (1 + tol)]
    v = min(max(value, lo), hi)
    if not inside:
        return float(v)
    return float(min(inside, key=lambda s: abs(math.log2(s / v))))


# --------------------------------------------------------------------------- distributions


@dataclass(frozen=True)
class Distribution:
    """A number, or ``uniform`` / ``log_uniform`` over ``[a, b]``, or ``choice`` of values."""

    kind: Literal["value", "uniform", "log_uniform", "choice"]
    values: tuple[float, ...]

    @classmethod
    def parse(cls, spec: Any, where: str, *, positive: bool = False) -> "Distribution":
        """``positive``: a camera value, read as everywhere (``"1/500"`` works too)."""
        def num(v):
            if positive:
                if not is_camera_value(v):
                    raise InputError(f"{where}: must be positive, got {v!r} (a number such "
                                     "as 400 or 1/500)")
                return parse_camera_value(v, where)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"{where}: {v!r} is not a finite number")
            return float(v)

        if isinstance(spec, (int, float, str)) and not isinstance(spec, bool):
            return cls("value", (num(spec),))
        if isinstance(spec, Mapping) and len(spec) == 1:
            (kind, arg), = spec.items()
            if kind in ("uniform", "log_uniform"):
                if not isinstance(arg, (list, tuple)) or len(arg) != 2:
                    raise InputError(f"{where}: {kind} needs [low, high]")
                a, b = num(arg[0]), num(arg[1])
                if b < a:
                    raise InputError(f"{where}: {kind} needs low <= high, got {list(arg)}")
                if kind == "log_uniform" and a <= 0:
                    raise InputError(f"{where}: log_uniform needs positive bounds")
                return cls(kind, (a, b))
            if kind == "choice":
                if not isinstance(arg, (list, tuple)) or not arg:
                    raise InputError(f"{where}: choice needs a non-empty list")
                return cls("choice", tuple(num(v) for v in arg))
        raise InputError(f"{where}: expected a number or one of {{uniform: [a, b]}}, "
                         f"{{log_uniform: [a, b]}}, {{choice: [...]}}, got {spec!r}")

    def sample(self, rng: np.random.Generator) -> float:
        if self.kind == "value":
            return self.values[0]
        if self.kind == "uniform":
            return float(rng.uniform(self.values[0], self.values[1]))
        if self.kind == "log_uniform":
            lo, hi = np.log(self.values)
            return float(np.exp(rng.uniform(lo, hi)))
        return float(self.values[int(rng.integers(len(self.values)))])

    def bounds(self) -> tuple[float, float]:
        return min(self.values), max(self.values)

    def to_dict(self) -> Any:
        if self.kind == "value":
            return self.values[0]
        return {self.kind: list(self.values)}


# --------------------------------------------------------------------------- the rule


@dataclass(frozen=True)
class ExposureRule:
    """A validated ``exposure`` section (see the module docstring)."""

    mode: ExposureMode = "auto"
    metering: MeteringMode = "incident"
    meter_calibration_k: float = METER_CALIBRATION_K
    ev_compensation: Distribution = Distribution("uniform", (-0.7, 0.7))
    program_shift_stops: Distribution = Distribution("uniform", (-1.0, 1.0))
    auto_iso_max: float | None = 3200.0
    handheld_limit_s: float | Literal["reciprocal"] | None = "reciprocal"
    metering_render: tuple[int, int, int] = (48, 32, 4)  # width, height, spp
    iso: Distribution | None = None
    exposure_time_s: Distribution | None = None
    f_number: Distribution | None = None
    round_to_thirds: bool = True

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"mode": self.mode, "round_to_thirds": self.round_to_thirds}
        if self.mode == "auto":
            w, h, spp = self.metering_render
            d.update(metering=self.metering, meter_calibration_k=self.meter_calibration_k,
                     ev_compensation=self.ev_compensation.to_dict(),
                     program_shift_stops=self.program_shift_stops.to_dict(),
                     auto_iso_max=self.auto_iso_max, handheld_limit_s=self.handheld_limit_s,
                     metering_render={"width": w, "height": h, "spp": spp})
        for key in ("iso", "exposure_time_s", "f_number"):
            v = getattr(self, key)
            if v is not None:
                d[key] = v.to_dict()
        return d


_COMMON_KEYS = {"mode", "round_to_thirds"}
_AUTO_KEYS = {"metering", "meter_calibration_k", "ev_compensation", "program_shift_stops",
              "auto_iso_max", "handheld_limit_s", "metering_render"}
_SETTING_KEYS = {"iso", "exposure_time_s", "f_number"}


def parse_exposure_config(section: Mapping[str, Any] | None, where: str = "exposure") -> ExposureRule:
    """Validate the ``exposure`` section of a scene config (``None``: the auto defaults).

    Raises :class:`InputError` naming the key for unknown keys and impossible values.
    """
    if section is None:
        return ExposureRule()
    if not isinstance(section, Mapping):
        raise InputError(f"{where}: must be a mapping, got {type(section).__name__}")
    mode = section.get("mode", "auto")
    if mode not in ("auto", "fixed", "sampled"):
        raise InputError(f"{where}.mode: must be auto, fixed or sampled, got {mode!r}")
    allowed = _COMMON_KEYS | (_AUTO_KEYS if mode == "auto" else _SETTING_KEYS)
    unknown = sorted(set(section) - allowed)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(unknown)} for mode {mode!r} "
                         f"(allowed: {', '.join(sorted(allowed))})")
    kwargs: dict[str, Any] = {"mode": mode}
    if "round_to_thirds" in section:
        if not isinstance(section["round_to_thirds"], bool):
            raise InputError(f"{where}.round_to_thirds: must be true or false")
        kwargs["round_to_thirds"] = section["round_to_thirds"]
    if mode == "auto":
        if "metering" in section:
            if section["metering"] not in ("incident", "average", "centre_weighted"):
                raise InputError(f"{where}.metering: must be incident, average or centre_weighted, "
                                 f"got {section['metering']!r}")
            kwargs["metering"] = section["metering"]
        if "meter_calibration_k" in section:
            k = Distribution.parse(section["meter_calibration_k"], f"{where}.meter_calibration_k",
                                   positive=True)
            if k.kind != "value":
                raise InputError(f"{where}.meter_calibration_k: must be a number")
            kwargs["meter_calibration_k"] = k.values[0]
        for key in ("ev_compensation", "program_shift_stops"):
            if key in section:
                kwargs[key] = Distribution.parse(section[key], f"{where}.{key}")
        if "auto_iso_max" in section:
            v = section["auto_iso_max"]
            if v is not None:
                v = Distribution.parse(v, f"{where}.auto_iso_max", positive=True)
                if v.kind != "value":
                    raise InputError(f"{where}.auto_iso_max: must be a number or null")
                v = v.values[0]
            kwargs["auto_iso_max"] = v
        if "handheld_limit_s" in section:
            v = section["handheld_limit_s"]
            if v not in (None, "reciprocal"):
                d = Distribution.parse(v, f"{where}.handheld_limit_s", positive=True)
                if d.kind != "value":
                    raise InputError(f"{where}.handheld_limit_s: a number of seconds, "
                                     "'reciprocal' or null")
                v = d.values[0]
            kwargs["handheld_limit_s"] = v
        if "metering_render" in section:
            mr = section["metering_render"]
            if not isinstance(mr, Mapping) or set(mr) - {"width", "height", "spp"}:
                raise InputError(f"{where}.metering_render: a mapping of width, height, spp")
            vals = []
            for key, default in (("width", 48), ("height", 32), ("spp", 4)):
                v = mr.get(key, default)
                if isinstance(v, bool) or not isinstance(v, int) or v < 1 or v > 4096:
                    raise InputError(f"{where}.metering_render.{key}: a positive integer, got {v!r}")
                vals.append(v)
            kwargs["metering_render"] = tuple(vals)
    else:
        for key in _SETTING_KEYS:
            if key in section:
                d = Distribution.parse(section[key], f"{where}.{key}", positive=True)
                if mode == "fixed" and d.kind != "value":
                    raise InputError(f"{where}.{key}: fixed mode needs a number "
                                     "(use mode: sampled for distributions)")
                kwargs[key] = d
    return ExposureRule(**kwargs)


# --------------------------------------------------------------------------- choosing settings


@dataclass(frozen=True)
class ExposureChoice:
    """What the exposure rule chose for one capture, and why."""

    iso: float
    exposure_time_s: float
    f_number: float
    mode: str
    metered_luminance_cd_m2: float | None = None
    ev100_metered: float | None = None
    ev_compensation: float = 0.0
    program_shift_stops: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = {"mode": self.mode, "iso": self.iso, "exposure_time_s": self.exposure_time_s,
             "f_number": self.f_number}
        if self.mode == "auto":
            d.update(metered_luminance_cd_m2=self.metered_luminance_cd_m2,
                     ev100_metered=self.ev100_metered, ev_compensation=self.ev_compensation,
                     program_shift_stops=self.program_shift_stops)
        d.update(self.details)
        return d


def handheld_limit(profile, focal_length_mm: float, rule: ExposureRule) -> float:
    """Longest exposure time the program line uses before raising ISO."""
    t_max = profile.exposure_time_s_max
    if rule.handheld_limit_s is None:
        return t_max
    if rule.handheld_limit_s == "reciprocal":
        diag = math.hypot(profile.sensor_width_mm, profile.sensor_height_mm)
        crop = FULL_FRAME_DIAGONAL_MM / diag
        return min(t_max, 1.0 / (focal_length_mm * crop))
    return min(t_max, float(rule.handheld_limit_s))


def _round(value: float, series, lo: float, hi: float, on: bool) -> float:
    return nearest_stop_value(value, series, lo, hi) if on else float(min(max(value, lo), hi))


def program_exposure(luminance_cd_m2: float, profile, focal_length_mm: float,
                     rule: ExposureRule, rng: np.random.Generator) -> ExposureChoice:
    """Auto exposure: meter reading -> (ISO, exposure time, F-number) on the program line."""
    ev_comp = rule.ev_compensation.sample(rng)
    shift = rule.program_shift_stops.sample(rng)
    k = rule.meter_calibration_k
    ev = math.log2(max(luminance_cd_m2, 1e-6) * profile.iso_base / k) - ev_comp
    n_lo, n_hi = profile.f_number_limits(focal_length_mm)
    av_lo, av_hi = 2 * math.log2(n_lo), 2 * math.log2(n_hi)
    t_hand = handheld_limit(profile, focal_length_mm, rule)
    t_min, t_max = profile.exposure_time_s_min, profile.exposure_time_s_max
    tv_hand = -math.log2(t_hand)
    # Program line: widest aperture until the hand-holdable time, then half a stop of
    # aperture and half a stop of shutter per stop of light; the shift trades them.
    ev_knee = av_lo + tv_hand
    av = av_lo + max(0.0, ev - ev_knee) / 2.0 + shift
    av = min(max(av, av_lo), av_hi)
    tv = ev - av
    t = 2.0 ** -tv
    iso = profile.iso_base
    iso_cap = profile.iso_max if rule.auto_iso_max is None else min(rule.auto_iso_max, profile.iso_max)
    iso_cap = max(iso_cap, profile.iso_min)
    if t > t_hand:  # too dark for a hand-held time at base ISO: raise ISO first
        iso = min(iso * t / t_hand, iso_cap)
        t = t * profile.iso_base / iso
    if t < t_min and av < av_hi:  # too bright: stop down before the shortest time
        av = min(av_hi, av + math.log2(t_min / t))
        t = 2.0 ** -(ev - av)
    n = 2.0 ** (av / 2.0)
    t = min(max(t, t_min), t_max)
    on = rule.round_to_thirds
    n = _round(n, F_NUMBER_THIRDS, n_lo, n_hi, on)
    t = _round(t, SHUTTER_THIRDS_S, t_min, t_max, on)
    iso = _round(iso, ISO_THIRDS, profile.iso_min, profile.iso_max, on)
    return ExposureChoice(iso=float(iso), exposure_time_s=float(t), f_number=float(n),
                          mode="auto", metered_luminance_cd_m2=float(luminance_cd_m2),
                          ev100_metered=ev100_from_luminance(luminance_cd_m2, k),
                          ev_compensation=float(ev_comp), program_shift_stops=float(shift))


def choose_exposure(rule: ExposureRule, profile, *, focal_length_mm: float,
                    scene_f_number: float, scene_exposure_time_s: float,
                    rng: np.random.Generator,
                    metered_luminance_cd_m2: float | None = None) -> ExposureChoice:
    """The camera settings of one capture under ``rule`` for a sensor ``profile``.

    ``auto`` needs ``metered_luminance_cd_m2`` (:func:`meter_luminance` of a pre-render);
    ``fixed`` and ``sampled`` use the scene's own F-number and exposure time for settings
    they do not give, and the profile's base ISO. Settings outside the profile's limits
    raise :class:`InputError`.
    """
    from .model import SensorModel

    if rule.mode == "auto":
        if metered_luminance_cd_m2 is None:
            raise InputError("auto exposure needs a metered luminance")
        return program_exposure(metered_luminance_cd_m2, profile, focal_length_mm, rule, rng)
    model = SensorModel(profile)
    values = {}
    for key, default in (("iso", profile.iso_base), ("exposure_time_s", scene_exposure_time_s),
                         ("f_number", scene_f_number)):
        d = getattr(rule, key)
        values[key] = default if d is None else d.sample(rng)
    if rule.mode == "sampled" and rule.round_to_thirds:
        n_lo, n_hi = profile.f_number_limits(focal_length_mm)
        values["iso"] = nearest_stop_value(values["iso"], ISO_THIRDS, profile.iso_min,
                                           profile.iso_max)
        values["exposure_time_s"] = nearest_stop_value(
            values["exposure_time_s"], SHUTTER_THIRDS_S, profile.exposure_time_s_min,
            profile.exposure_time_s_max)
        if rule.f_number is not None:
            values["f_number"] = nearest_stop_value(values["f_number"], F_NUMBER_THIRDS,
                                                    n_lo, n_hi)
    model.check_iso(values["iso"])
    model.check_exposure_time(values["exposure_time_s"])
    if not values["f_number"] > 0:
        raise InputError(f"f_number must be positive, got {values['f_number']!r}")
    return ExposureChoice(iso=float(values["iso"]), exposure_time_s=float(values["exposure_time_s"]),
                          f_number=float(values["f_number"]), mode=rule.mode)


def check_rule_against_profile(rule: ExposureRule, profile, where: str = "exposure") -> None:
    """Fail early (before any rendering) when fixed/sampled settings leave the profile."""
    from .model import SensorModel

    model = SensorModel(profile)
    if rule.mode == "auto":
        return
    if rule.iso is not None:
        for v in rule.iso.bounds():
            try:
                model.check_iso(v)
            except InputError as exc:
                raise InputError(f"{where}.iso: {exc}") from None
    if rule.exposure_time_s is not None:
        for v in rule.exposure_time_s.bounds():
            try:
                model.check_exposure_time(v)
            except InputError as exc:
                raise InputError(f"{where}.exposure_time_s: {exc}") from None


def locked_aperture_exposure(luminance_cd_m2: float, profile, focal_length_mm: float,
                             f_number: float, rule: ExposureRule,
                             rng: np.random.Generator) -> ExposureChoice:
    """Auto exposure with the F-number given (a further capture of one render).

    EV compensation and program shift are sampled as in :func:`program_exposure`; the
    aperture cannot move, so the shift trades exposure time against auto-ISO instead
    (positive: longer time, lower ISO), within the profile's limits.
    """
    ev_comp = rule.ev_compensation.sample(rng)
    shift = rule.program_shift_stops.sample(rng)
    k = rule.meter_calibration_k
    ev = math.log2(max(luminance_cd_m2, 1e-6) * profile.iso_base / k) - ev_comp
    t = f_number ** 2 / 2.0 ** ev  # at base ISO
    t_hand = handheld_limit(profile, focal_length_mm, rule)
    t_min, t_max = profile.exposure_time_s_min, profile.exposure_time_s_max
    iso_cap = profile.iso_max if rule.auto_iso_max is None else min(rule.auto_iso_max, profile.iso_max)
    iso_cap = max(iso_cap, profile.iso_min)
    iso = profile.iso_base
    if t > t_hand:
        iso = min(iso * t / t_hand, iso_cap)
        t = t * profile.iso_base / iso
    exposure = t * iso  # what the meter asks for, in seconds x ISO
    iso = min(max(iso * 2.0 ** -shift, profile.iso_min), iso_cap)
    t = min(max(exposure / iso, t_min), t_max)
    on = rule.round_to_thirds
    t = _round(t, SHUTTER_THIRDS_S, t_min, t_max, on)
    iso = _round(iso, ISO_THIRDS, profile.iso_min, profile.iso_max, on)
    return ExposureChoice(iso=float(iso), exposure_time_s=float(t), f_number=float(f_number),
                          mode="auto", metered_luminance_cd_m2=float(luminance_cd_m2),
                          ev100_metered=ev100_from_luminance(luminance_cd_m2, k),
                          ev_compensation=float(ev_comp), program_shift_stops=float(shift),
                          details={"aperture": "locked to the render's (capture 0)"})
