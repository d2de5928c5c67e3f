"""The scene config: its schema (:data:`SCHEMA`), defaults, validation and YAML loading.

A scene config is a plain dict of sections (``objects``, ``street``, ``lighting``,
``camera``, ``labels``, ``render``); every leaf is a number, range, probability, flag or
weight table with a default and an allowed interval. :func:`load_scene_config` reads
``scenes/street.yaml`` (or a user's file) and :func:`validate_config` fills the defaults
and names the first bad key, value and allowed range in one sentence.

>>> cfg = validate_config({"camera": {"f_number": [4, 8]}})
>>> cfg["camera"]["f_number"], cfg["street"]["lanes"]
([4.0, 8.0], [2, 4])
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rawsight_format.yamlio import read_yaml

from ..errors import InputError

DEFAULT_CONFIG_PATH = Path(__file__).resolve().parents[2] / "scenes" / "street.yaml"
#: Top-level config sections this module validates; every other section (for example
#: ``exposure``, owned by the sensor model) is passed through untouched. ``textures``
#: (optional, like ``assets``: absent means flat colours, and the scenes and bytes of
#: every config written before it) turns on procedural and library textures.
OWN_SECTIONS = ("objects", "street", "lighting", "camera", "labels", "render")
#: Own sections that are validated only when present: a config without ``assets`` (every
#: config written before the asset library, e.g. ``datasets/bench.yaml``) stays procedural
#: and its validated form has no ``assets`` key, so its datasets keep their bytes; likewise
#: without ``textures`` every surface is one flat colour, and without ``context`` (street
#: furniture and intersections, :mod:`synth.scene.context`) a scene draws nothing more than
#: it drew before.
OPTIONAL_SECTIONS = ("assets", "textures", "context")
#: Subsections of own or optional sections that are validated (and present in the
#: validated config) only when given: ``context.clouds`` (a cloud layer in the sky,
#: :mod:`synth.scene.clouds`) and ``context.slope`` (a street that climbs or falls,
#: :mod:`synth.scene.terrain`). A ``context`` written before them (``datasets/bench-v2.yaml``)
#: validates to what it did, and draws what it drew.
OPTIONAL_SUBSECTIONS = ("context.clouds", "context.slope")
#: Keys recorded (in the validated config) only when given, for the same reason: the
#: denoiser's ``cleanAux`` mode and the guides' samples per pixel (issue 24; left out, the
#: renderer's defaults: off and 8), so a config written before them validates to what it did.
OPTIONAL_LEAVES = ("render.denoiser_clean_aux", "render.guide_spp")
#: Texture atlas sizes (texels per side) a config may ask for (``textures.atlas_size``).
TEXTURE_ATLAS_SIZES = (256, 512, 1024, 2048)
#: Object slots a library model can fill (``assets.library_share``): the target classes
#: (pedestrians and parked bicycles; riders and ridden bicycles stay procedural), sidewalk
#: props (in place of a procedural box) and vegetation (in place of a tree or bush).
LIBRARY_SLOTS = ("car", "person", "bicycle", "prop", "vegetation")


def is_finite_number(x: Any) -> bool:
    """An int or float (not a bool) that is finite."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class _Spec:
    """One config value: its kind, default and allowed range."""

    kind: str  # range | int_range | number | int | prob | bool | weights
    default: Any
    lo: float | None = None
    hi: float | None = None
    log: bool = False  # ranges: sample log-uniformly
    names: tuple[str, ...] = ()  # weights: the allowed names

    def allowed(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "weights":
            return f"a mapping of {{{', '.join(self.names)}}} to weights >= 0, not all 0"
        if self.kind == "prob":
            return "a number in [0, 1]"
        span = f"[{_fmt(self.lo)}, {_fmt(self.hi)}]"
        if self.kind in ("range", "int_range"):
            what = "integers" if self.kind == "int_range" else "numbers"
            return f"[min, max] (or one value) with both {what} in {span} and min <= max"
        return f"{'an integer' if self.kind == 'int' else 'a number'} in {span}"


def _fmt(x: float | None) -> str:
    if x is None:
        return "?"
    return f"{x:g}"


def _r(default, lo, hi, log=False) -> _Spec:
    return _Spec("range", list(default), lo, hi, log)


def _ir(default, lo, hi) -> _Spec:
    return _Spec("int_range", list(default), lo, hi)


def _n(default, lo, hi) -> _Spec:
    return _Spec("number", default, lo, hi)


def _i(default, lo, hi) -> _Spec:
    return _Spec("int", default, lo, hi)


def _p(default) -> _Spec:
    return _Spec("prob", default, 0.0, 1.0)


def _w(default: dict) -> _Spec:
    return _Spec("weights", dict(default), names=tuple(default))


SCHEMA: dict[str, Any] = {
    "objects": {
        "car": {
            "count": _ir([2, 6], 0, 40),
            "styles": _w({"sedan": 0.5, "suv": 0.3, "van": 0.2}),
            "moving_fraction": _p(0.5),
            "speed_m_s": _r([3.0, 14.0], 0.0, 60.0),
            "distance_m": _r([4.0, 45.0], 1.0, 500.0),
        },
        "person": {
            "count": _ir([1, 5], 0, 40),
            "height_m": _r([1.5, 1.95], 0.9, 2.3),
            "walking_fraction": _p(0.6),
            "speed_m_s": _r([0.8, 1.8], 0.0, 5.0),
            "crossing_fraction": _p(0.15),
            "distance_m": _r([3.0, 30.0], 1.0, 500.0),
        },
        "bicycle": {
            "count": _ir([0, 3], 0, 30),
            "ridden_fraction": _p(0.6),
            "speed_m_s": _r([2.0, 7.0], 0.0, 20.0),
            "distance_m": _r([3.0, 30.0], 1.0, 500.0),
        },
        "distractors": {
            "poles": _ir([2, 6], 0, 40),
            "boxes": _ir([1, 4], 0, 40),
            "vegetation": _ir([1, 5], 0, 40),
            "buildings_per_side": _ir([3, 6], 0, 30),
        },
        "placement_tries": _i(300, 1, 100000),
        "in_view_margin": _n(0.05, -0.5, 0.5),
        "max_frame_fraction": _n(0.8, 0.05, 10.0),
    },
    "street": {
        "lanes": _ir([2, 4], 1, 8),
        "lane_width_m": _r([2.8, 3.6], 2.2, 5.0),
        "sidewalk_width_m": _r([2.0, 5.0], 0.5, 15.0),
        "curb_height_m": _r([0.10, 0.16], 0.0, 0.4),
        "length_m": _n(220.0, 40.0, 3000.0),
        "building_height_m": _r([6.0, 24.0], 2.5, 150.0),
        "building_setback_m": _r([0.0, 3.0], 0.0, 40.0),
        "crosswalk_probability": _p(0.3),
    },
    "lighting": {
        "kinds": _w({"sunsky": 0.55, "overcast": 0.25, "night": 0.2}),
        "sun_elevation_deg": _r([-6.0, 75.0], -8.0, 90.0),
        "sun_azimuth_deg": _r([0.0, 360.0], -360.0, 720.0),
        "turbidity": _r([2.0, 5.0], 1.5, 8.0),
        "overcast_illuminance_lux": _r([1000.0, 25000.0], 50.0, 80000.0, log=True),
        "night_sky_luminance_cd_m2": _r([0.001, 0.02], 1e-6, 1.0, log=True),
        "lamps_on_below_lux": _n(400.0, 0.0, 1e6),
        "lamp_spacing_m": _r([20.0, 35.0], 5.0, 200.0),
        "lamp_height_m": _r([6.0, 9.0], 2.5, 20.0),
        "lamp_intensity_cd": _r([800.0, 3000.0], 1.0, 1e6, log=True),
        "headlight_intensity_cd": _r([6000.0, 20000.0], 10.0, 1e6, log=True),
        "parked_lights_on_fraction": _p(0.1),
    },
    "camera": {
        "sensor_width_mm": _n(23.2, 1.0, 100.0),
        "sensor_height_mm": _n(15.4, 1.0, 100.0),
        "focal_length_mm": _r([18.0, 55.0], 2.0, 2000.0),
        "f_number": _r([2.8, 16.0], 0.95, 64.0, log=True),
        "exposure_time_s": _r([0.0005, 0.033], 1e-6, 60.0, log=True),
        "focus_on_object_fraction": _p(0.8),
        "focus_distance_m": _r([3.0, 40.0], 0.2, 10000.0, log=True),
        "modes": _w({"car_mounted": 0.5, "handheld": 0.5}),
        "car_mounted": {
            "height_m": _r([1.2, 1.6], 0.3, 4.0),
            "yaw_deg": _r([-6.0, 6.0], -60.0, 60.0),
            "pitch_deg": _r([-4.0, 2.0], -45.0, 45.0),
        },
        "handheld": {
            "height_m": _r([1.35, 1.8], 0.3, 4.0),
            "yaw_deg": _r([10.0, 70.0], 0.0, 90.0),
            "pitch_deg": _r([-7.0, 3.0], -60.0, 60.0),
            "roll_deg": _r([-2.0, 2.0], -30.0, 30.0),
        },
    },
    "labels": {
        "drop_below_frame_fraction": _p(0.0002),
        "difficult_below_frame_fraction": _p(0.001),
        "difficult_above_occlusion": _p(0.85),
    },
    "assets": {
        "library_share": {slot: _p(share) for slot, share in (
            ("car", 0.7), ("person", 0.6), ("bicycle", 0.5), ("prop", 0.6),
            ("vegetation", 0.5))},
        "vehicles": _ir([0, 2], 0, 10),
    },
    "textures": {
        "enabled": _Spec("bool", True),
        "atlas_size": _i(1024, 256, 2048),
    },
    "context": {
        "intersection_probability": _p(0.5),
        "cross_street_width_m": _r([6.0, 10.0], 3.0, 30.0),
        "cross_street_distance_m": _r([12.0, 60.0], 5.0, 1000.0),
        "traffic_lights": _Spec("bool", True),
        "sign_poles": _ir([1, 3], 0, 20),
        "bollard_rows": _ir([0, 2], 0, 10),
        "fences": _ir([0, 2], 0, 10),
        "bike_racks": _ir([0, 2], 0, 10),
        "bicycles_per_rack": _ir([1, 4], 0, 8),
        "parked_rows": _ir([1, 2], 0, 6),
        "parked_row_cars": _ir([3, 6], 1, 20),
        "street_trees_probability": _p(0.6),
        "street_tree_spacing_m": _r([7.0, 12.0], 3.0, 100.0),
        # Optional subsections (OPTIONAL_SUBSECTIONS): validated only when given.
        "clouds": {
            "probability": _p(0.7),
            "cover": _r([0.15, 0.7], 0.0, 1.0),
        },
        "slope": {
            "probability": _p(0.5),
            "grade": _r([-0.08, 0.08], -0.15, 0.15),
        },
    },
    "render": {
        "max_depth": _i(5, 1, 64),
        "denoise": _Spec("bool", True),
        "measure_denoised_noise": _Spec("bool", False),
        "max_subframes": _i(16, 1, 256),
        "subframe_blur_px": _n(1.0, 0.05, 1000.0),
        "russian_roulette_depth": _i(2, 1, 64),
        "denoiser_clean_aux": _Spec("bool", False),
        "guide_spp": _i(8, 1, 1024),
    },
}


def default_config() -> dict:
    """The built-in defaults (what ``scenes/street.yaml`` spells out), as a plain dict;
    without the optional ``assets`` section (procedural scenes; its defaults are
    ``validate_config({"assets": {}})["assets"]``)."""

    def walk(node, path):
        if isinstance(node, _Spec):
            return copy.deepcopy(node.default)
        return {k: walk(v, f"{path}.{k}") for k, v in node.items()
                if f"{path}.{k}" not in OPTIONAL_LEAVES}

    return {k: walk(v, k) for k, v in SCHEMA.items() if k not in OPTIONAL_SECTIONS}


def _bad(source: str, path: str, value: Any, spec_or_msg) -> InputError:
    allowed = spec_or_msg.allowed() if isinstance(spec_or_msg, _Spec) else spec_or_msg
    return InputError(f"{source}: {path} = {value!r} is not allowed; allowed: {allowed}")


def _check_leaf(spec: _Spec, value: Any, source: str, path: str) -> Any:
    """``value`` checked against ``spec`` and normalised (floats, ``[lo, hi]`` lists,
    complete weight tables); else :class:`InputError` naming ``path``."""
    kind = spec.kind
    if kind == "bool":
        if not isinstance(value, bool):
            raise _bad(source, path, value, spec)
        return value
    if kind == "weights":
        if not isinstance(value, Mapping) or not value:
            raise _bad(source, path, value, spec)
        out = {}
        for name, weight in value.items():
            if name not in spec.names:
                raise _bad(source, f"{path}.{name}", weight,
                           f"names in {{{', '.join(spec.names)}}}")
            if not is_finite_number(weight) or weight < 0:
                raise _bad(source, f"{path}.{name}", weight, "a weight >= 0")
            out[name] = float(weight)
        if sum(out.values()) <= 0:
            raise _bad(source, path, value, spec)
        return {n: out.get(n, 0.0) for n in spec.names}
    if kind in ("range", "int_range"):
        values = value if isinstance(value, (list, tuple)) else [value]
        if len(values) == 1:
            values = [values[0], values[0]]
        ok = len(values) == 2 and all(is_finite_number(v) for v in values)
        if ok and kind == "int_range":
            ok = all(float(v).is_integer() for v in values)
        if ok:
            lo, hi = float(values[0]), float(values[1])
            ok = spec.lo <= lo <= hi <= spec.hi
        if not ok:
            raise _bad(source, path, value, spec)
        return [int(lo), int(hi)] if kind == "int_range" else [lo, hi]
    if kind in ("number", "int", "prob"):
        ok = is_finite_number(value) and spec.lo <= value <= spec.hi
        if ok and kind == "int":
            ok = float(value).is_integer()
        if not ok:
            raise _bad(source, path, value, spec)
        return int(value) if kind == "int" else float(value)
    raise AssertionError(kind)  # pragma: no cover


def _validate_section(schema: dict, user: Any, source: str, prefix: str) -> dict:
    if user is None:
        user = {}
    if not isinstance(user, Mapping):
        raise _bad(source, prefix, user, "a mapping of keys to values")
    for key in user:
        if key not in schema:
            raise InputError(
                f"{source}: unknown key {prefix}.{key}; allowed keys in {prefix}: "
                f"{', '.join(schema)}"
            )
    out = {}
    for key, spec in schema.items():
        path = f"{prefix}.{key}"
        if isinstance(spec, dict):
            if path in OPTIONAL_SUBSECTIONS and key not in user:
                continue
            out[key] = _validate_section(spec, user.get(key), source, path)
        elif key in user:
            out[key] = _check_leaf(spec, user[key], source, path)
        elif path in OPTIONAL_LEAVES:
            continue
        else:
            out[key] = copy.deepcopy(spec.default)
    return out


def validate_config(config: Mapping, source: str = "config") -> dict:
    """Check a config mapping against :data:`SCHEMA`; return it complete (defaults filled).

    Raises :class:`synth.errors.InputError` naming the key, the value and what is allowed.
    Sections not in :data:`OWN_SECTIONS` (``exposure``, ...) are copied through untouched.

    >>> validate_config({"camera": {"f_number": [0.5, 8]}})
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: config: camera.f_number = [0.5, 8] is not allowed; allowed: [min, max] (or one value) with both numbers in [0.95, 64] and min <= max
    """
    if not isinstance(config, Mapping):
        raise InputError(f"{source}: the config must be a mapping of sections, got "
                         f"{type(config).__name__}")
    out: dict = {}
    for key, value in config.items():
        if key not in OWN_SECTIONS + OPTIONAL_SECTIONS:
            out[key] = copy.deepcopy(value)
    for key in OWN_SECTIONS:
        out[key] = _validate_section(SCHEMA[key], config.get(key), source, key)
    for key in OPTIONAL_SECTIONS:
        if key in config:
            out[key] = _validate_section(SCHEMA[key], config[key], source, key)
    if "textures" in out and out["textures"]["atlas_size"] not in TEXTURE_ATLAS_SIZES:
        raise _bad(source, "textures.atlas_size", out["textures"]["atlas_size"],
                   f"one of {', '.join(map(str, TEXTURE_ATLAS_SIZES))}")
    lab = out["labels"]
    if lab["difficult_below_frame_fraction"] < lab["drop_below_frame_fraction"]:
        raise InputError(
            f"{source}: labels.difficult_below_frame_fraction = "
            f"{lab['difficult_below_frame_fraction']} is not allowed; allowed: >= "
            f"labels.drop_below_frame_fraction ({lab['drop_below_frame_fraction']})"
        )
    return out


def library_requested(config: Mapping) -> bool:
    """Whether a validated config asks for library models (an ``assets`` section with a
    ``library_share`` above 0 or library vehicles); False for procedural configs.

    >>> library_requested(validate_config({})), library_requested(validate_config({"assets": {}}))
    (False, True)
    >>> library_requested(validate_config({"assets": {"library_share": {s: 0 for s in
    ...     LIBRARY_SLOTS}, "vehicles": 0}}))
    False
    """
    assets = config.get("assets")
    if not assets:
        return False
    return any(v > 0 for v in assets["library_share"].values()) or assets["vehicles"][1] > 0


def load_scene_config(path: str | Path | None = None) -> dict:
    """Read and validate a scene config (YAML). ``None``: ``scenes/street.yaml``.

    Falls back to the built-in defaults when ``path`` is None and the default file is not
    installed. Bad values raise :class:`synth.errors.InputError` naming the file, the key,
    the value and the allowed range.
    """
    if path is None:
        if not DEFAULT_CONFIG_PATH.is_file():
            return validate_config(default_config(), "built-in defaults")
        path = DEFAULT_CONFIG_PATH
    path = Path(path)
    data = read_yaml(path, "scene config")
    if data is None:
        data = {}
    return validate_config(data, str(path))
