"""Sensor profiles: loading and validating ``scenes/sensors/NAME.yaml`` (:func:`load_profile`).

A profile is data: every number is ``{value, source}``; values that could not be sourced say
``assumption`` (see :attr:`SensorProfile.assumptions`). :mod:`synth.sensor` holds the
physical model that uses them and re-exports these names.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from rawsight_format.yamlio import read_yaml

from .. import units
from ..errors import InputError

CFAPattern = Literal["RGGB", "GRBG", "GBRG", "BGGR"]
CFA_PATTERNS: tuple[str, ...] = ("RGGB", "GRBG", "GBRG", "BGGR")
CHANNEL_INDEX = {"R": 0, "G": 1, "B": 2}
SENSORS_DIR = Path(__file__).resolve().parents[2] / "scenes" / "sensors"
#: Linear Rec.709 (D65) RGB -> CIE XYZ, the primaries of the renderer's radiance bands.
REC709_TO_XYZ = np.array([
    [0.4124564, 0.3575761, 0.1804375],
    [0.2126729, 0.7151522, 0.0721750],
    [0.0193339, 0.1191920, 0.9503041],
])
_NAME_RE = re.compile(r"^[a-z0-9][a-z0-9_.-]*$")


# --------------------------------------------------------------------------- profiles


@dataclass(frozen=True)
class SensorProfile:
    """One camera's sensor (and kit lens) as data. Units are in the field names.

    ``colour_response[c][b]``: effective quantum efficiency (electrons per photon) of camera
    channel ``c`` (R, G, B) to photons in scene band ``b`` (R 600-700, G 500-600,
    B 400-500 nm). ``color_matrix``: DNG ColorMatrix1, XYZ (D65) -> camera RGB, row-major.
    """

    name: str
    make: str
    model: str
    description: str
    width: int
    height: int
    pixel_pitch_um: float
    cfa_pattern: str
    adc_bits: int
    black_level_dn: int
    white_level_dn: int
    color_matrix: tuple[float, ...]
    colour_response: tuple[tuple[float, float, float], ...]
    full_well_e: float
    iso_base: float
    iso_min: float
    iso_max: float
    gain_dn_per_e_at_base_iso: float
    read_noise_pre_e: float
    read_noise_post_e_at_base_iso: float
    dark_current_e_per_s: float
    prnu_fraction: float
    dsnu_e: float
    row_noise_e: float
    exposure_time_s_min: float
    exposure_time_s_max: float
    lens_name: str
    lens_focal_length_mm: tuple[float, float]
    lens_f_number_min: tuple[float, float]
    lens_f_number_max: tuple[float, float]
    lens_transmission: float
    fixed_pattern_seed: int
    sources: Mapping[str, str] = field(default_factory=dict)
    path: str | None = None

    @property
    def assumptions(self) -> list[str]:
        """Fields whose source says ``assumption`` (could not be sourced)."""
        return sorted(k for k, v in self.sources.items() if v.lower().startswith("assumption"))

    @property
    def sensor_width_mm(self) -> float:
        return self.width * self.pixel_pitch_um * 1e-3

    @property
    def sensor_height_mm(self) -> float:
        return self.height * self.pixel_pitch_um * 1e-3

    @property
    def as_shot_neutral(self) -> tuple[float, float, float]:
        """Camera RGB of a D65 (Rec.709 white) neutral, green = 1: DNG AsShotNeutral."""
        cam = np.asarray(self.color_matrix).reshape(3, 3) @ REC709_TO_XYZ @ np.ones(3)
        cam = cam / cam[1]
        return tuple(float(v) for v in cam)

    def f_number_limits(self, focal_length_mm: float) -> tuple[float, float]:
        """Widest and narrowest F-number of the profile's lens at a focal length.

        Zoom lenses get darker as they zoom in: interpolated linearly in focal length
        between the lens's two ends (focal lengths outside its range use the nearest end).
        """
        f0, f1 = self.lens_focal_length_mm
        u = 0.0 if f1 <= f0 else min(max((focal_length_mm - f0) / (f1 - f0), 0.0), 1.0)
        lo = self.lens_f_number_min[0] + u * (self.lens_f_number_min[1] - self.lens_f_number_min[0])
        hi = self.lens_f_number_max[0] + u * (self.lens_f_number_max[1] - self.lens_f_number_max[0])
        return float(lo), float(hi)

    def summary(self) -> dict[str, Any]:
        """The profile as plain data (for meta files and manifests)."""
        return {
            "name": self.name, "make": self.make, "model": self.model,
            "width": self.width, "height": self.height,
            "pixel_pitch_um": self.pixel_pitch_um, "cfa_pattern": self.cfa_pattern,
            "adc_bits": self.adc_bits, "black_level_dn": self.black_level_dn,
            "white_level_dn": self.white_level_dn,
            "color_matrix": list(self.color_matrix),
            "colour_response": [list(r) for r in self.colour_response],
            "full_well_e": self.full_well_e,
            "iso": {"base": self.iso_base, "min": self.iso_min, "max": self.iso_max},
            "gain_dn_per_e_at_base_iso": self.gain_dn_per_e_at_base_iso,
            "read_noise_e": {"pre_amplifier": self.read_noise_pre_e,
                             "post_amplifier_at_base_iso": self.read_noise_post_e_at_base_iso},
            "dark_current_e_per_s": self.dark_current_e_per_s,
            "prnu_fraction": self.prnu_fraction, "dsnu_e": self.dsnu_e,
            "row_noise_e": self.row_noise_e,
            "exposure_time_s": [self.exposure_time_s_min, self.exposure_time_s_max],
            "lens": {"name": self.lens_name,
                     "focal_length_mm": list(self.lens_focal_length_mm),
                     "f_number_min": list(self.lens_f_number_min),
                     "f_number_max": list(self.lens_f_number_max),
                     "transmission": self.lens_transmission},
            "fixed_pattern_seed": self.fixed_pattern_seed,
            "assumptions": self.assumptions,
        }


def available_profiles(directory: str | os.PathLike | None = None) -> list[str]:
    """Names of the shipped sensor profiles (``scenes/sensors/*.yaml``)."""
    d = Path(directory) if directory is not None else SENSORS_DIR
    return sorted(p.stem for p in d.glob("*.yaml"))


def _resolve_profile_path(name_or_path: str | os.PathLike) -> Path:
    s = os.fspath(name_or_path)
    if s.endswith((".yaml", ".yml")) or os.sep in s or "/" in s:
        p = Path(s)
        if not p.is_file():
            raise InputError(f"{p}: no such sensor profile file")
        return p
    if not _NAME_RE.match(s):
        raise InputError(f"sensor name {s!r} is not a profile name (letters, digits, '-', '_')")
    p = SENSORS_DIR / f"{s}.yaml"
    if not p.is_file():
        known = ", ".join(available_profiles()) or "none"
        raise InputError(f"unknown sensor {s!r}; known sensors: {known} "
                         f"(or give the path of a profile .yaml)")
    return p


class _Fields:
    """Reads ``{value: ..., source: ...}`` entries of a profile, with clear errors."""

    def __init__(self, data: Mapping[str, Any], where: str):
        self.data, self.where = data, where
        self.sources: dict[str, str] = {}

    def get(self, key: str, required: bool = True, default: Any = None) -> Any:
        if key not in self.data:
            if required:
                raise InputError(f"{self.where}: missing field {key!r}")
            return default
        entry = self.data[key]
        if not isinstance(entry, Mapping) or "value" not in entry or "source" not in entry:
            raise InputError(f"{self.where}: field {key!r} must be a mapping with 'value' and "
                             f"'source' (say 'assumption: ...' when it cannot be sourced)")
        src = entry["source"]
        if not isinstance(src, str) or not src.strip():
            raise InputError(f"{self.where}: field {key!r} has an empty source")
        self.sources[key] = src.strip()
        return entry["value"]

    def number(self, key: str, *, lo: float | None = None, hi: float | None = None,
               lo_open: bool = False, value: Any = None, required: bool = True,
               default: float | None = None) -> float:
        v = self.get(key, required=required, default=default) if value is None else value
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"{self.where}: {key} must be a finite number, got {v!r}")
        v = float(v)
        if lo is not None and (v < lo or (lo_open and v == lo)):
            raise InputError(f"{self.where}: {key} must be {'>' if lo_open else '>='} {lo}, got {v}")
        if hi is not None and v > hi:
            raise InputError(f"{self.where}: {key} must be <= {hi}, got {v}")
        return v

    def pair(self, key: str, value: Any, *, lo: float = 0.0) -> tuple[float, float]:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise InputError(f"{self.where}: {key} must be a list of two numbers, got {value!r}")
        a, b = (self.number(key, lo=lo, lo_open=True, value=x) for x in value)
        if b < a:
            raise InputError(f"{self.where}: {key} must be [low, high], got {value!r}")
        return a, b


def colour_response_from_matrix(color_matrix: Sequence[float], qe_green: float) -> np.ndarray:
    """Effective QE ``3 x 3`` (camera channel x scene band) from a DNG ColorMatrix.

    Camera RGB is ``CM @ XYZ``; the scene bands are Rec.709 primaries, so camera RGB is
    proportional to ``CM @ REC709_TO_XYZ @ radiance`` (radiance in energy units). Per photon
    of band ``b`` that is a factor ``E_b / E_G`` (photon energy ratio) more; scaled so that
    the green channel's QE in the green band is ``qe_green``.

    >>> qe = colour_response_from_matrix([1, 0, 0, 0, 1, 0, 0, 0, 1], 0.5)
    >>> round(float(qe[1, 1]), 3)
    0.5
    """
    cam = np.asarray(color_matrix, dtype=np.float64).reshape(3, 3) @ REC709_TO_XYZ
    energy = 1.0 / np.asarray(units.BAND_CENTRES_NM)  # proportional to photon energy
    per_photon = cam * (energy / energy[1])[None, :]
    return per_photon * (qe_green / per_photon[1, 1])


def load_profile(name_or_path: str | os.PathLike) -> SensorProfile:
    """Load and validate a sensor profile by name (``nikon-d3200``) or by path.

    Raises :class:`InputError` naming the file and the field for anything missing,
    unsourced or physically impossible.
    """
    path = _resolve_profile_path(name_or_path)
    where = str(path)
    data = read_yaml(path, "sensor profile")
    if not isinstance(data, Mapping):
        raise InputError(f"{where}: a sensor profile must be a mapping")
    f = _Fields(data, where)
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise InputError(f"{where}: name must be a lowercase profile name, got {name!r}")
    make = str(data.get("make", "rawsight"))
    model = str(data.get("model", name))
    description = str(data.get("description", ""))

    res = f.get("resolution")
    if not (isinstance(res, (list, tuple)) and len(res) == 2
            and all(isinstance(v, int) and v > 0 for v in res)):
        raise InputError(f"{where}: resolution must be [width, height] in photosites, got {res!r}")
    width, height = int(res[0]), int(res[1])
    pitch = f.number("pixel_pitch_um", lo=0.1, hi=100.0)
    pattern = f.get("cfa_pattern")
    if pattern not in CFA_PATTERNS:
        raise InputError(f"{where}: cfa_pattern must be one of {', '.join(CFA_PATTERNS)}, got {pattern!r}")
    bits = f.get("adc_bits")
    if not isinstance(bits, int) or not 8 <= bits <= 16:
        raise InputError(f"{where}: adc_bits must be an integer 8..16, got {bits!r}")
    black = f.number("black_level_dn", lo=0)
    white = f.number("white_level_dn", lo=1)
    if not (black == int(black) and white == int(white)) or not black < white <= 2 ** bits - 1:
        raise InputError(f"{where}: need integer 0 <= black_level_dn < white_level_dn <= "
                         f"2^adc_bits - 1 = {2 ** bits - 1}, got {black}, {white}")
    cm = f.get("color_matrix")
    if not (isinstance(cm, (list, tuple)) and len(cm) == 9
            and all(isinstance(v, (int, float)) and math.isfinite(v) for v in cm)):
        raise InputError(f"{where}: color_matrix must be 9 numbers (XYZ D65 -> camera, row-major)")
    cm = tuple(float(v) for v in cm)
    if abs(np.linalg.det(np.reshape(cm, (3, 3)))) < 1e-9:
        raise InputError(f"{where}: color_matrix is singular")
    if "colour_response" in data:
        qe = np.asarray(f.get("colour_response"), dtype=np.float64)
        if qe.shape != (3, 3) or not np.isfinite(qe).all() or (qe < 0).any() or (qe > 1).any():
            raise InputError(f"{where}: colour_response must be 3 x 3 quantum efficiencies in [0, 1]")
    else:
        qe_green = f.number("quantum_efficiency_green", lo=0.0, hi=1.0, lo_open=True)
        qe = colour_response_from_matrix(cm, qe_green)
        if (qe < -1e-9).any() or (qe > 1).any():
            raise InputError(f"{where}: the colour response derived from color_matrix has "
                             f"entries outside [0, 1]; give colour_response explicitly")
        qe = np.clip(qe, 0.0, 1.0)
    if (qe.sum(axis=1) <= 0).any():
        raise InputError(f"{where}: every CFA channel needs some quantum efficiency")
    fwc = f.number("full_well_e", lo=1.0)
    iso = f.get("iso")
    if not isinstance(iso, Mapping) or not {"base", "min", "max"} <= set(iso):
        raise InputError(f"{where}: iso must be a mapping with base, min and max")
    iso_base = f.number("iso.base", lo=1, value=iso["base"])
    iso_min = f.number("iso.min", lo=1, value=iso["min"])
    iso_max = f.number("iso.max", lo=1, value=iso["max"])
    if not iso_min <= iso_base <= iso_max:
        raise InputError(f"{where}: need iso min <= base <= max, got {iso_min}, {iso_base}, {iso_max}")
    gain = f.number("conversion_gain_dn_per_e_at_base_iso", lo=0.0, lo_open=True)
    rn = f.get("read_noise_e")
    if not isinstance(rn, Mapping) or not {"pre_amplifier", "post_amplifier_at_base_iso"} <= set(rn):
        raise InputError(f"{where}: read_noise_e needs pre_amplifier and post_amplifier_at_base_iso")
    rn_pre = f.number("read_noise_e.pre_amplifier", lo=0, value=rn["pre_amplifier"])
    rn_post = f.number("read_noise_e.post_amplifier_at_base_iso", lo=0,
                       value=rn["post_amplifier_at_base_iso"])
    dark = f.number("dark_current_e_per_s", lo=0)
    prnu = f.number("prnu_fraction", lo=0, hi=0.5)
    dsnu = f.number("dsnu_e", lo=0)
    row = f.number("row_noise_e", lo=0, required=False, default=0.0) if "row_noise_e" in data else 0.0
    t_range = f.pair("exposure_time_s", f.get("exposure_time_s"))
    lens = f.get("lens")
    if not isinstance(lens, Mapping):
        raise InputError(f"{where}: lens must be a mapping (name, focal_length_mm, f_number_min, "
                         "f_number_max, transmission)")
    for key in ("focal_length_mm", "f_number_min", "f_number_max", "transmission"):
        if key not in lens:
            raise InputError(f"{where}: lens needs {key}")
    fl = f.pair("lens.focal_length_mm", lens["focal_length_mm"])
    n_min = f.pair("lens.f_number_min", lens["f_number_min"], lo=0.5)
    n_max = f.pair("lens.f_number_max", lens["f_number_max"], lo=0.5)
    if n_max[0] < n_min[0] or n_max[1] < n_min[1]:
        raise InputError(f"{where}: lens f_number_max must not be below f_number_min")
    transmission = f.number("lens.transmission", lo=0.0, hi=1.0, lo_open=True,
                            value=lens["transmission"])
    seed = data.get("fixed_pattern_seed", 0)
    if not isinstance(seed, int) or seed < 0:
        raise InputError(f"{where}: fixed_pattern_seed must be a non-negative integer")
    return SensorProfile(
        name=name, make=make, model=model, description=description,
        width=width, height=height, pixel_pitch_um=pitch, cfa_pattern=pattern,
        adc_bits=bits, black_level_dn=int(black), white_level_dn=int(white),
        color_matrix=cm, colour_response=tuple(tuple(float(v) for v in r) for r in qe),
        full_well_e=fwc, iso_base=iso_base, iso_min=iso_min, iso_max=iso_max,
        gain_dn_per_e_at_base_iso=gain, read_noise_pre_e=rn_pre,
        read_noise_post_e_at_base_iso=rn_post, dark_current_e_per_s=dark,
        prnu_fraction=prnu, dsnu_e=dsnu, row_noise_e=row,
        exposure_time_s_min=t_range[0], exposure_time_s_max=t_range[1],
        lens_name=str(lens.get("name", "")), lens_focal_length_mm=fl,
        lens_f_number_min=n_min, lens_f_number_max=n_max, lens_transmission=transmission,
        fixed_pattern_seed=seed, sources=dict(f.sources), path=where,
    )
