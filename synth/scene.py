"""Street scenes as plain data, and their seeded sampling from a config (no Mitsuba here).

A :class:`Scene` holds everything needed to render one image: the objects (cars, persons,
bicycles and distractors, each with a 1-based instance id, class, pose, velocity, shape
parameters and materials), the street, the lighting and the camera (:class:`CameraSpec`,
physical units). It is JSON-able (:meth:`Scene.to_dict` / :meth:`Scene.from_dict`) and
the renderer (:mod:`synth.render`) is a backend that reads it.

World frame: metres, ``y`` up, the street runs along ``z``, the camera starts near
``z = 0``. Object frames: origin on the ground below the object's centre, ``+z`` local is
the heading (``yaw_deg = 0`` faces ``+z``, ``90`` faces ``+x``), ``y`` up.

Sampling: :func:`sample_scene` draws every random choice from ONE
``numpy.random.Generator`` that the caller passes in; same config + same seed gives the
same scene (and, through the renderer, the same bytes).

>>> cfg = load_scene_config()
>>> a = sample_scene(cfg, np.random.default_rng(7), seed=7)
>>> b = sample_scene(cfg, np.random.default_rng(7), seed=7)
>>> a == b and Scene.from_dict(a.to_dict()) == a
True
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import sky as skymod
from .errors import InputError
from .units import K_LUMINANCE, radiance_from_luminance

CLASSES = ("car", "person", "bicycle")
LIGHTING_KINDS = ("sunsky", "overcast", "night")
CAMERA_MODES = ("car_mounted", "handheld")
CAR_STYLES = ("sedan", "suv", "van")
#: BSDF families the renderer knows (see docs/rendering.md for what each is).
MATERIAL_KINDS = (
    "paint", "paint_metallic", "paint_matte", "glass", "window", "rubber", "plastic",
    "metal", "chrome", "cloth", "skin", "matte", "lamp",
)
DEFAULT_CONFIG_PATH = Path(__file__).resolve().parents[1] / "scenes" / "street.yaml"
#: Top-level config sections this module validates; every other section (for example
#: ``exposure``, owned by the sensor model) is passed through untouched.
OWN_SECTIONS = ("objects", "street", "lighting", "camera", "labels", "render")


# --------------------------------------------------------------------------- config schema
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
    "render": {
        "max_depth": _i(5, 1, 64),
        "denoise": _Spec("bool", True),
        "measure_denoised_noise": _Spec("bool", True),
        "max_subframes": _i(16, 1, 256),
        "subframe_blur_px": _n(1.0, 0.05, 1000.0),
    },
}


def default_config() -> dict:
    """The built-in defaults (what ``scenes/street.yaml`` spells out), as a plain dict."""

    def walk(node):
        if isinstance(node, _Spec):
            return copy.deepcopy(node.default)
        return {k: walk(v) for k, v in node.items()}

    return {k: walk(v) for k, v in SCHEMA.items()}


def _bad(source: str, path: str, value: Any, spec_or_msg) -> InputError:
    allowed = spec_or_msg.allowed() if isinstance(spec_or_msg, _Spec) else spec_or_msg
    return InputError(f"{source}: {path} = {value!r} is not allowed; allowed: {allowed}")


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _check_leaf(spec: _Spec, value: Any, source: str, path: str) -> Any:
    k = spec.kind
    if k == "bool":
        if not isinstance(value, bool):
            raise _bad(source, path, value, spec)
        return value
    if k == "weights":
        if not isinstance(value, Mapping) or not value:
            raise _bad(source, path, value, spec)
        out = {}
        for name, w in value.items():
            if name not in spec.names:
                raise _bad(source, f"{path}.{name}", w, f"names in {{{', '.join(spec.names)}}}")
            if not _is_number(w) or w < 0:
                raise _bad(source, f"{path}.{name}", w, "a weight >= 0")
            out[name] = float(w)
        if sum(out.values()) <= 0:
            raise _bad(source, path, value, spec)
        return {n: out.get(n, 0.0) for n in spec.names}
    if k in ("range", "int_range"):
        vals = value if isinstance(value, (list, tuple)) else [value]
        if len(vals) == 1:
            vals = [vals[0], vals[0]]
        ok = len(vals) == 2 and all(_is_number(v) for v in vals)
        if ok and k == "int_range":
            ok = all(float(v).is_integer() for v in vals)
        if ok:
            lo, hi = float(vals[0]), float(vals[1])
            ok = spec.lo <= lo <= hi <= spec.hi
        if not ok:
            raise _bad(source, path, value, spec)
        return [int(lo), int(hi)] if k == "int_range" else [lo, hi]
    if k in ("number", "int", "prob"):
        ok = _is_number(value) and spec.lo <= value <= spec.hi
        if ok and k == "int":
            ok = float(value).is_integer()
        if not ok:
            raise _bad(source, path, value, spec)
        return int(value) if k == "int" else float(value)
    raise AssertionError(k)  # pragma: no cover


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
            out[key] = _validate_section(spec, user.get(key), source, path)
        elif key in user:
            out[key] = _check_leaf(spec, user[key], source, path)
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
    synth.errors.InputError: config: camera.f_number = [0.5, 8] is not allowed; allowed: [min, max] (or one value) with both numbers in [0.95, 64] and min <= max
    """
    if not isinstance(config, Mapping):
        raise InputError(f"{source}: the config must be a mapping of sections, got "
                         f"{type(config).__name__}")
    out: dict = {}
    for key, value in config.items():
        if key not in OWN_SECTIONS:
            out[key] = copy.deepcopy(value)
    for key in OWN_SECTIONS:
        out[key] = _validate_section(SCHEMA[key], config.get(key), source, key)
    lab = out["labels"]
    if lab["difficult_below_frame_fraction"] < lab["drop_below_frame_fraction"]:
        raise InputError(
            f"{source}: labels.difficult_below_frame_fraction = "
            f"{lab['difficult_below_frame_fraction']} is not allowed; allowed: >= "
            f"labels.drop_below_frame_fraction ({lab['drop_below_frame_fraction']})"
        )
    return out


def load_scene_config(path: str | Path | None = None) -> dict:
    """Read and validate a scene config (YAML). ``None``: ``scenes/street.yaml``.

    Falls back to the built-in defaults when ``path`` is None and the default file is not
    installed. Bad values raise :class:`synth.errors.InputError` naming the file, the key,
    the value and the allowed range.
    """
    import yaml

    if path is None:
        if not DEFAULT_CONFIG_PATH.is_file():
            return validate_config(default_config(), "built-in defaults")
        path = DEFAULT_CONFIG_PATH
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read the scene config ({exc.strerror or exc})")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a UTF-8 text file, so not a scene config") from None
    try:
        data = yaml.safe_load(text)
    except RecursionError:
        raise InputError(f"{path}: not valid YAML (nested too deeply)") from None
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = f" (line {line + 1})" if line is not None else ""
        raise InputError(f"{path}: not valid YAML{where}")
    if data is None:
        data = {}
    return validate_config(data, str(path))


# --------------------------------------------------------------------------- plain data
def _t3(x) -> tuple[float, float, float]:
    v = tuple(float(a) for a in x)
    if len(v) != 3:
        raise InputError(f"expected 3 numbers, got {list(x)!r}")
    return v  # type: ignore[return-value]


@dataclass(frozen=True)
class Material:
    """A surface: BSDF family (:data:`MATERIAL_KINDS`), linear-RGB colour in [0, 1] and,
    for emitters, radiance in :data:`synth.units.RADIANCE_UNIT`."""

    kind: str
    color: tuple[float, float, float] = (0.5, 0.5, 0.5)
    emission: tuple[float, float, float] | None = None

    def __post_init__(self):
        if self.kind not in MATERIAL_KINDS:
            raise InputError(f"material kind {self.kind!r} is not one of {MATERIAL_KINDS}")


@dataclass(frozen=True)
class Pose:
    """Object pose at mid-exposure: ground contact point (m) and heading (deg)."""

    position_m: tuple[float, float, float]
    yaw_deg: float = 0.0

    def heading(self) -> np.ndarray:
        a = math.radians(self.yaw_deg)
        return np.array([math.sin(a), 0.0, math.cos(a)])


@dataclass(frozen=True)
class SceneObject:
    """One object. ``cls`` is a target class or None (distractor); ``asset`` names the
    mesh builder in :mod:`synth.assets` and ``params`` its shape parameters; ``materials``
    maps the asset's part names to materials. ``rides``: for a rider, the bicycle's id."""

    id: int
    cls: str | None
    asset: str
    pose: Pose
    velocity_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    params: dict = field(default_factory=dict)
    materials: dict = field(default_factory=dict)
    rides: int | None = None

    def __post_init__(self):
        if not isinstance(self.id, int) or not 1 <= self.id <= 65535:
            raise InputError(f"object id {self.id!r} must be an integer in [1, 65535]")
        if self.cls is not None and self.cls not in CLASSES:
            raise InputError(f"object {self.id}: class {self.cls!r} is not one of {CLASSES}")

    @property
    def moving(self) -> bool:
        return any(v != 0.0 for v in self.velocity_m_s)


@dataclass(frozen=True)
class SpotLight:
    """A spot emitter (car headlight). ``intensity`` in W sr^-1 nm^-1 per band
    (luminous intensity ``intensity_cd`` candela)."""

    position_m: tuple[float, float, float]
    direction: tuple[float, float, float]
    intensity: tuple[float, float, float]
    intensity_cd: float
    cutoff_deg: float = 35.0
    beam_width_deg: float = 22.0
    owner_id: int | None = None


@dataclass(frozen=True)
class Lighting:
    """Sun, sky and artificial lights.

    ``kind``: ``sunsky`` (clear sky with the sun; below the horizon: twilight, sky
    only), ``overcast`` or ``night``. ``sky_model`` is the sky's luminance distribution
    (``clear`` / ``overcast`` / ``night``), scaled so that its horizontal illuminance is
    ``sky_illuminance_lux``. ``sun_irradiance`` is direct-normal, W m^-2 nm^-1 per band
    (zero when there is no sun). ``illuminance_lux`` is the total horizontal illuminance
    from sun and sky; ``lamp_illuminance_lux`` the illuminance below a street lamp (when
    lamps are on).
    """

    kind: str
    sky_model: str
    sun_elevation_deg: float
    sun_azimuth_deg: float
    turbidity: float
    sky_illuminance_lux: float
    sun_irradiance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lamps_on: bool = False
    lamp_illuminance_lux: float | None = None
    spots: tuple[SpotLight, ...] = ()

    def __post_init__(self):
        if self.kind not in LIGHTING_KINDS:
            raise InputError(f"lighting kind {self.kind!r} is not one of {LIGHTING_KINDS}")

    @property
    def sun_direction(self) -> np.ndarray:
        """Unit vector from the ground towards the sun (y up)."""
        return skymod.direction(self.sun_elevation_deg, self.sun_azimuth_deg)

    @property
    def has_sun(self) -> bool:
        return any(v > 0.0 for v in self.sun_irradiance)

    @property
    def sun_illuminance_lux(self) -> float:
        """Direct-normal illuminance of the sun (lux)."""
        return skymod.illuminance_lux(self.sun_irradiance)

    @property
    def illuminance_lux(self) -> float:
        """Horizontal illuminance from sun and sky (lux)."""
        sin_h = max(math.sin(math.radians(self.sun_elevation_deg)), 0.0)
        return self.sky_illuminance_lux + self.sun_illuminance_lux * sin_h

    def scaled(self, sun: float = 1.0, sky: float = 1.0) -> Lighting:
        """The same lighting with the sun and sky scaled (linearity tests, what-ifs)."""
        return dataclasses.replace(
            self,
            sun_irradiance=tuple(float(v) * sun for v in self.sun_irradiance),
            sky_illuminance_lux=self.sky_illuminance_lux * sky,
        )


@dataclass(frozen=True)
class Street:
    """Road, markings and sidewalks (background: instance id 0)."""

    lanes: int = 2
    lane_width_m: float = 3.2
    sidewalk_width_m: float = 3.0
    curb_height_m: float = 0.13
    length_m: float = 220.0
    z_start_m: float = -60.0
    center_line: str = "dashed_white"  # dashed_white | double_yellow | solid_white | none
    crosswalk_z_m: float | None = None
    materials: dict = field(default_factory=dict)

    @property
    def road_width_m(self) -> float:
        return self.lanes * self.lane_width_m

    def lane_centre_x(self, i: int) -> float:
        return -self.road_width_m / 2 + (i + 0.5) * self.lane_width_m

    def lane_heading_sign(self, i: int) -> int:
        """+1 for lanes driving towards +z (right-hand traffic: x <= 0), else -1."""
        return 1 if self.lanes == 1 or self.lane_centre_x(i) <= 1e-9 else -1


@dataclass(frozen=True, kw_only=True)
class CameraSpec:
    """A physical camera: thin lens, sensor size, settings and pose.

    ``focal_length_mm`` and the sensor width fix the horizontal field of view; the
    aperture radius is ``focal_length_mm / (2 f_number)`` (in metres in the scene);
    ``focus_distance_m`` is the distance of the plane in focus; ``exposure_time_s`` is
    the shutter interval centred on the scene's instant (motion blur). Pose: position,
    look-at point and up vector, world metres.

    >>> cam = CameraSpec(focal_length_mm=35.0, f_number=4.0, position_m=(0, 1.5, 0),
    ...                  look_at_m=(0, 1.5, 10))
    >>> round(cam.aperture_radius_m * 1000, 3), round(cam.fov_x_deg, 2)
    (4.375, 36.67)
    """

    focal_length_mm: float
    sensor_width_mm: float = 23.2
    sensor_height_mm: float = 15.4
    f_number: float = 5.6
    focus_distance_m: float = 10.0
    exposure_time_s: float = 0.01
    position_m: tuple[float, float, float] = (0.0, 1.4, 0.0)
    look_at_m: tuple[float, float, float] = (0.0, 1.4, 10.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    mode: str = "car_mounted"

    def __post_init__(self):
        checks = (
            ("focal_length_mm", 0.5, 5000.0),
            ("sensor_width_mm", 0.5, 200.0),
            ("sensor_height_mm", 0.5, 200.0),
            ("f_number", 0.5, 128.0),
            ("focus_distance_m", 0.01, 1e6),
            ("exposure_time_s", 1e-7, 3600.0),
        )
        for name, lo, hi in checks:
            v = getattr(self, name)
            if not _is_number(v) or not lo <= v <= hi:
                raise InputError(f"camera {name} = {v!r} is impossible; allowed: a number "
                                 f"in [{lo:g}, {hi:g}]")
        for name in ("position_m", "look_at_m", "up"):
            v = getattr(self, name)
            if len(v) != 3 or not all(_is_number(a) for a in v):
                raise InputError(f"camera {name} = {v!r} must be 3 finite numbers")
        fwd = np.subtract(self.look_at_m, self.position_m)
        if np.linalg.norm(fwd) < 1e-9:
            raise InputError("camera look_at_m equals position_m: no viewing direction")
        if np.linalg.norm(np.cross(fwd, self.up)) < 1e-9 * np.linalg.norm(fwd):
            raise InputError("camera up is parallel to the viewing direction")

    @property
    def aperture_radius_m(self) -> float:
        return self.focal_length_mm / 1000.0 / (2.0 * self.f_number)

    @property
    def fov_x_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.sensor_width_mm / (2.0 * self.focal_length_mm)))

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, right, up) unit vectors of the image plane in world coordinates."""
        f = np.subtract(self.look_at_m, self.position_m).astype(np.float64)
        f /= np.linalg.norm(f)
        r = np.cross(f, np.asarray(self.up, dtype=np.float64))
        r /= np.linalg.norm(r)
        u = np.cross(r, f)
        return f, r, u

    def focal_length_px(self, width: int) -> float:
        return self.focal_length_mm / self.sensor_width_mm * width

    def project(self, points_m: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """Pinhole projection of world points (N x 3) to pixel coordinates (N x 2).

        Pixel coordinates follow docs/dataset-format.md (origin at the top-left corner of
        the top-left pixel, x right, y down). Square pixels: the vertical field of view
        follows the image aspect. Returns ``(uv, depth_m)``; depth <= 0 is behind the
        camera.
        """
        p = np.atleast_2d(np.asarray(points_m, dtype=np.float64)) - np.asarray(self.position_m)
        f, r, u = self.frame()
        depth = p @ f
        fpx = self.focal_length_px(width)
        safe = np.where(np.abs(depth) < 1e-9, 1e-9, depth)
        x = width / 2.0 + fpx * (p @ r) / safe
        y = height / 2.0 - fpx * (p @ u) / safe
        return np.stack([x, y], axis=-1), depth

    def in_view(self, point_m, margin: float = 0.0) -> bool:
        """Whether a point projects inside the sensor (shrunk by ``margin`` of its size)."""
        w = 1000
        h = max(1, int(round(w * self.sensor_height_mm / self.sensor_width_mm)))
        uv, depth = self.project(np.asarray(point_m)[None], w, h)
        if depth[0] <= 0.1:
            return False
        x, y = uv[0]
        return (margin * w <= x <= (1 - margin) * w) and (margin * h <= y <= (1 - margin) * h)


@dataclass(frozen=True)
class Scene:
    """Everything sampled for one image (plain data; JSON via :meth:`to_dict`)."""

    objects: tuple[SceneObject, ...]
    street: Street
    lighting: Lighting
    camera: CameraSpec
    seed: int | None = None

    def __post_init__(self):
        ids = [o.id for o in self.objects]
        if len(set(ids)) != len(ids):
            raise InputError("scene object ids must be unique")

    def with_camera(self, **changes) -> Scene:
        """A copy with camera fields replaced (``f_number``, ``exposure_time_s``, ...).

        Raises :class:`InputError` for unknown fields or impossible values.
        """
        names = {f.name for f in dataclasses.fields(CameraSpec)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise InputError(f"unknown camera field(s) {', '.join(unknown)}; "
                             f"known: {', '.join(sorted(names))}")
        changes = {k: (_t3(v) if k in ("position_m", "look_at_m", "up") else v)
                   for k, v in changes.items()}
        return dataclasses.replace(self, camera=dataclasses.replace(self.camera, **changes))

    def object(self, obj_id: int) -> SceneObject:
        for o in self.objects:
            if o.id == obj_id:
                return o
        raise KeyError(obj_id)

    def targets(self) -> tuple[SceneObject, ...]:
        return tuple(o for o in self.objects if o.cls is not None)

    def to_dict(self) -> dict:
        """JSON-able dict (lists for tuples); :meth:`from_dict` inverts it exactly."""
        return _jsonable(dataclasses.asdict(self))

    @classmethod
    def from_dict(cls, d: Mapping) -> Scene:
        """Rebuild a scene from :meth:`to_dict` output (extra keys such as ``render``, the
        renderer's stats in ``scene.json``, are ignored)."""
        try:
            return _scene_from_dict(d)
        except InputError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"not a valid scene description ({type(exc).__name__}: {exc})")

    def summary(self) -> dict:
        """Small dict for meta files: lighting, illuminance (lux), counts per class."""
        counts = {c: 0 for c in CLASSES}
        distractors = 0
        for o in self.objects:
            if o.cls is None:
                distractors += 1
            else:
                counts[o.cls] += 1
        lt = self.lighting
        return {
            "lighting": lt.kind,
            "illuminance_lux": round(lt.illuminance_lux, 4),
            "sun_elevation_deg": round(lt.sun_elevation_deg, 3) if lt.kind == "sunsky" else None,
            "lamps_on": lt.lamps_on,
            "lamp_illuminance_lux": (None if lt.lamp_illuminance_lux is None
                                     else round(lt.lamp_illuminance_lux, 3)),
            "headlights": len(lt.spots),
            "camera_mode": self.camera.mode,
            "counts": counts,
            "distractors": distractors,
            "moving": sum(1 for o in self.objects if o.moving),
            "seed": self.seed,
        }


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    return x


def _material_from(d: Mapping) -> Material:
    em = d.get("emission")
    return Material(kind=d["kind"], color=_t3(d["color"]), emission=None if em is None else _t3(em))


def _scene_from_dict(d: Mapping) -> Scene:
    objs = []
    for o in d["objects"]:
        objs.append(SceneObject(
            id=int(o["id"]), cls=o["cls"], asset=o["asset"],
            pose=Pose(_t3(o["pose"]["position_m"]), float(o["pose"]["yaw_deg"])),
            velocity_m_s=_t3(o["velocity_m_s"]),
            params=_jsonable(o.get("params", {})),
            materials={k: _material_from(m) for k, m in o.get("materials", {}).items()},
            rides=o.get("rides"),
        ))
    s = d["street"]
    street = Street(
        lanes=int(s["lanes"]), lane_width_m=float(s["lane_width_m"]),
        sidewalk_width_m=float(s["sidewalk_width_m"]), curb_height_m=float(s["curb_height_m"]),
        length_m=float(s["length_m"]), z_start_m=float(s["z_start_m"]),
        center_line=s["center_line"],
        crosswalk_z_m=None if s.get("crosswalk_z_m") is None else float(s["crosswalk_z_m"]),
        materials={k: _material_from(m) for k, m in s.get("materials", {}).items()},
    )
    lt = d["lighting"]
    spots = tuple(SpotLight(
        position_m=_t3(sp["position_m"]), direction=_t3(sp["direction"]),
        intensity=_t3(sp["intensity"]), intensity_cd=float(sp["intensity_cd"]),
        cutoff_deg=float(sp["cutoff_deg"]), beam_width_deg=float(sp["beam_width_deg"]),
        owner_id=sp.get("owner_id"),
    ) for sp in lt.get("spots", []))
    lighting = Lighting(
        kind=lt["kind"], sky_model=lt["sky_model"],
        sun_elevation_deg=float(lt["sun_elevation_deg"]),
        sun_azimuth_deg=float(lt["sun_azimuth_deg"]), turbidity=float(lt["turbidity"]),
        sky_illuminance_lux=float(lt["sky_illuminance_lux"]),
        sun_irradiance=_t3(lt["sun_irradiance"]), lamps_on=bool(lt["lamps_on"]),
        lamp_illuminance_lux=(None if lt.get("lamp_illuminance_lux") is None
                              else float(lt["lamp_illuminance_lux"])),
        spots=spots,
    )
    c = dict(d["camera"])
    for k in ("position_m", "look_at_m", "up"):
        c[k] = _t3(c[k])
    camera = CameraSpec(**c)
    seed = d.get("seed")
    return Scene(objects=tuple(objs), street=street, lighting=lighting, camera=camera,
                 seed=None if seed is None else int(seed))


# --------------------------------------------------------------------------- sampling helpers
def _u(rng: np.random.Generator, lohi: Sequence[float], log: bool = False) -> float:
    lo, hi = float(lohi[0]), float(lohi[1])
    if hi <= lo:
        return lo
    if log:
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return float(rng.uniform(lo, hi))


def _count(rng: np.random.Generator, lohi: Sequence[int]) -> int:
    return int(rng.integers(int(lohi[0]), int(lohi[1]) + 1))


def _choose(rng: np.random.Generator, weights: Mapping[str, float]) -> str:
    names = list(weights)
    w = np.asarray([weights[n] for n in names], dtype=np.float64)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def srgb_to_linear(c) -> tuple[float, float, float]:
    """sRGB-encoded colour in [0, 1] to linear RGB (the renderer's reflectance)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return tuple(float(v) for v in lin)  # type: ignore[return-value]


def _hsv(h: float, s: float, v: float) -> tuple[float, float, float]:
    import colorsys

    return srgb_to_linear(colorsys.hsv_to_rgb(h % 1.0, s, v))


def _jitter(rng, color, amount=0.08) -> tuple[float, float, float]:
    c = np.asarray(color) * np.exp(rng.normal(0.0, amount, 3))
    return tuple(float(v) for v in np.clip(c, 0.002, 0.92))  # type: ignore[return-value]


# Car paint colours (sRGB) and their market shares, roughly.
CAR_PALETTE = (
    ("white", (0.93, 0.93, 0.92), 0.23), ("black", (0.04, 0.04, 0.045), 0.19),
    ("grey", (0.42, 0.43, 0.45), 0.16), ("silver", (0.72, 0.73, 0.75), 0.13),
    ("blue", (0.10, 0.22, 0.55), 0.09), ("red", (0.62, 0.05, 0.05), 0.08),
    ("beige", (0.70, 0.62, 0.48), 0.03), ("brown", (0.32, 0.20, 0.12), 0.03),
    ("green", (0.12, 0.35, 0.18), 0.02), ("yellow", (0.90, 0.72, 0.10), 0.02),
    ("orange", (0.85, 0.38, 0.08), 0.01), ("dark_blue", (0.05, 0.08, 0.22), 0.01),
)


def _car_paint(rng) -> Material:
    names = [p[0] for p in CAR_PALETTE]
    w = np.asarray([p[2] for p in CAR_PALETTE])
    i = int(rng.choice(len(names), p=w / w.sum()))
    name, srgb, _ = CAR_PALETTE[i]
    color = _jitter(rng, srgb_to_linear(srgb), 0.1)
    r = rng.uniform()
    if name in ("silver", "grey"):
        kind = "paint_metallic" if r < 0.8 else "paint"
    else:
        kind = "paint_metallic" if r < 0.3 else ("paint_matte" if r > 0.95 else "paint")
    return Material(kind, color)


def _cloth(rng, dark_bias: float = 0.5) -> Material:
    # Albedos from ~0.02 (black) to ~0.8 (white); many clothes are dark.
    v = float(rng.uniform(0.08, 0.95) ** (1.0 + dark_bias))
    s = float(rng.uniform(0.0, 0.85))
    return Material("cloth", _hsv(rng.uniform(), s, v))


def _skin(rng) -> Material:
    t = rng.uniform()
    dark = np.array([0.10, 0.055, 0.035])
    light = np.array([0.62, 0.43, 0.33])
    return Material("skin", _jitter(rng, dark + (light - dark) * t, 0.06))


def _hair(rng) -> Material:
    options = ((0.012, 0.010, 0.009), (0.06, 0.035, 0.02), (0.25, 0.16, 0.07),
               (0.35, 0.34, 0.33), (0.15, 0.06, 0.03))
    return Material("cloth", _jitter(rng, options[int(rng.integers(len(options)))], 0.15))


# --------------------------------------------------------------------------- object samplers
def _sample_car(rng, cfg, style) -> dict:
    """Shape parameters of a car (metres)."""
    if style == "sedan":
        L, W, H = rng.uniform(4.2, 5.0), rng.uniform(1.72, 1.88), rng.uniform(1.38, 1.50)
        cabin = (rng.uniform(0.30, 0.36), rng.uniform(0.62, 0.70))  # start, end (fraction)
        belt = rng.uniform(0.60, 0.68)  # beltline as fraction of height
    elif style == "suv":
        L, W, H = rng.uniform(4.3, 4.95), rng.uniform(1.80, 1.98), rng.uniform(1.62, 1.85)
        cabin = (rng.uniform(0.12, 0.18), rng.uniform(0.64, 0.72))
        belt = rng.uniform(0.56, 0.62)
    else:  # van
        L, W, H = rng.uniform(4.8, 5.6), rng.uniform(1.90, 2.05), rng.uniform(1.90, 2.30)
        cabin = (rng.uniform(0.02, 0.06), rng.uniform(0.76, 0.82))
        belt = rng.uniform(0.48, 0.55)
    wheel_r = {"sedan": (0.30, 0.34), "suv": (0.35, 0.39), "van": (0.33, 0.37)}[style]
    return {
        "style": style, "length_m": float(L), "width_m": float(W), "height_m": float(H),
        "cabin_start": float(cabin[0]), "cabin_end": float(cabin[1]), "belt": float(belt),
        "wheel_radius_m": float(rng.uniform(*wheel_r)),
        "wheelbase_frac": float(rng.uniform(0.58, 0.64)),
        "clearance_m": float(rng.uniform(0.13, 0.22) if style != "sedan" else rng.uniform(0.11, 0.16)),
        "windshield_rake": float(rng.uniform(0.45, 0.75) if style != "van" else rng.uniform(0.25, 0.45)),
        "rear_rake": float(rng.uniform(0.35, 0.7) if style == "sedan" else rng.uniform(0.05, 0.2)),
        "cargo_windows": bool(style != "van" or rng.uniform() < 0.4),
        "lights_on": False,
    }


def _car_materials(rng, lights: tuple | None) -> dict:
    """Materials of a car; ``lights`` = (headlight, taillight) emission when they are on
    (one pair per scene, so that the renderer merges all car lights into few emitters)."""
    paint = _car_paint(rng)
    tyre = Material("rubber", _jitter(rng, (0.025, 0.025, 0.027), 0.1))
    rim = Material("metal", _jitter(rng, (0.6, 0.6, 0.62), 0.15)) if rng.uniform() < 0.7 \
        else Material("plastic", (0.03, 0.03, 0.03))
    trim = Material("plastic", _jitter(rng, (0.03, 0.03, 0.032), 0.2)) if rng.uniform() < 0.7 \
        else paint
    head_em, tail_em = lights if lights else (None, None)
    return {
        "body": paint,
        "glass": Material("glass", (0.9, 0.9, 0.9)),
        "interior": Material("matte", _jitter(rng, (0.03, 0.03, 0.03), 0.2)),
        "tyre": tyre, "rim": rim, "trim": trim,
        "headlight": Material("lamp" if head_em else "plastic", (0.8, 0.8, 0.78), head_em),
        "taillight": Material("lamp" if tail_em else "plastic", (0.45, 0.02, 0.02), tail_em),
        "plate": Material("matte", (0.75, 0.75, 0.72)),
    }


def _sample_person(rng, height_m: float, posture: str) -> dict:
    return {
        "height_m": float(height_m),
        "posture": posture,  # standing | walking | riding
        "phase": float(rng.uniform(0.0, 2 * math.pi)),
        "stride": float(rng.uniform(0.7, 1.0)),
        "build": float(rng.uniform(0.85, 1.2)),  # girth scale
        "shoulder": float(rng.uniform(0.22, 0.26)),  # shoulder width / height
        "arm_spread_deg": float(rng.uniform(3.0, 12.0)),
        "sleeves": "long" if rng.uniform() < 0.55 else "short",
        "legwear": ["trousers", "shorts", "skirt"][int(rng.choice(3, p=[0.7, 0.15, 0.15]))],
        "hair": ["short", "long", "none", "hat"][int(rng.choice(4, p=[0.5, 0.3, 0.1, 0.1]))],
        "backpack": bool(rng.uniform() < 0.2),
        "head_scale": float(rng.uniform(0.95, 1.06)),
    }


def _person_materials(rng) -> dict:
    top = _cloth(rng, 0.6)
    bottom = _cloth(rng, 0.9) if rng.uniform() < 0.6 else \
        Material("cloth", _jitter(rng, srgb_to_linear((0.18, 0.24, 0.40)), 0.12))  # jeans
    return {
        "skin": _skin(rng), "top": top, "bottom": bottom, "hair": _hair(rng),
        "shoes": Material("rubber", _jitter(rng, (0.03, 0.03, 0.03), 0.5)),
        "bag": _cloth(rng, 1.0),
    }


def _sample_bicycle(rng) -> dict:
    return {
        "wheel_radius_m": float(rng.uniform(0.31, 0.355)),
        "wheelbase_m": float(rng.uniform(1.0, 1.12)),
        "frame": ["diamond", "step_through", "sloping"][int(rng.choice(3, p=[0.5, 0.25, 0.25]))],
        "seat_height_m": float(rng.uniform(0.85, 1.0)),
        "bar_height_m": float(rng.uniform(0.95, 1.12)),
        "bar_width_m": float(rng.uniform(0.5, 0.64)),
        "spokes": int(rng.choice([12, 16, 18])),
        "crank_phase": float(rng.uniform(0.0, 2 * math.pi)),
        "basket": bool(rng.uniform() < 0.15),
    }


def _bicycle_materials(rng) -> dict:
    if rng.uniform() < 0.35:
        frame = Material("paint", _jitter(rng, (0.02, 0.02, 0.02) if rng.uniform() < 0.5
                                           else (0.7, 0.7, 0.7), 0.1))
    else:
        frame = Material("paint", _hsv(rng.uniform(), rng.uniform(0.5, 1.0), rng.uniform(0.3, 0.9)))
    return {
        "frame": frame,
        "tyre": Material("rubber", (0.025, 0.025, 0.025)),
        "metal": Material("metal", _jitter(rng, (0.55, 0.55, 0.57), 0.1)),
        "saddle": Material("plastic", _jitter(rng, (0.02, 0.02, 0.02), 0.3)),
    }


@dataclass
class _Footprint:
    """Oriented rectangle on the ground (for non-overlap tests)."""

    x: float
    z: float
    half_len: float
    half_wid: float
    yaw_deg: float

    def corners(self) -> np.ndarray:
        a = math.radians(self.yaw_deg)
        fwd = np.array([math.sin(a), math.cos(a)])
        side = np.array([math.cos(a), -math.sin(a)])
        c = np.array([self.x, self.z])
        return np.array([c + sf * self.half_len * fwd + ss * self.half_wid * side
                         for sf, ss in ((1, 1), (1, -1), (-1, -1), (-1, 1))])

    def overlaps(self, other: _Footprint) -> bool:
        a, b = self.corners(), other.corners()
        for poly in (a, b):
            for i in range(4):
                edge = poly[(i + 1) % 4] - poly[i]
                axis = np.array([-edge[1], edge[0]])
                pa, pb = a @ axis, b @ axis
                if pa.max() < pb.min() or pb.max() < pa.min():
                    return False
        return True


class _Placer:
    """Rejection sampler for ground positions that are in view and do not overlap."""

    def __init__(self, rng, camera: CameraSpec, tries: int, margin: float, max_fraction: float):
        self.rng = rng
        self.camera = camera
        self.tries = tries
        self.margin = margin
        self.max_fraction = max_fraction
        self.fwd = camera.frame()[0]
        self.taken: list[_Footprint] = []
        cam = np.asarray(camera.position_m)
        self.taken.append(_Footprint(cam[0], cam[2], 1.2, 1.2, 0.0))  # room for the camera

    def place(self, sample_xz, half_len, half_wid, yaw_fn, height_m, ground_y_fn,
              distance_m) -> tuple[float, float, float, float] | None:
        """A free, in-view ground spot ``(x, y, z, yaw)`` or None. Objects whose height
        (or length) would exceed ``max_fraction`` of the frame's height (width) are
        moved further away."""
        cam = np.asarray(self.camera.position_m)
        for _ in range(self.tries):
            x, z = sample_xz()
            d = math.hypot(x - cam[0], z - cam[2])
            if not distance_m[0] <= d <= distance_m[1]:
                continue
            y = ground_y_fn(x)
            centre = np.array([x, y + 0.5 * height_m, z])
            if not self.camera.in_view(centre, self.margin):
                continue
            depth = float((centre - cam) @ self.fwd)
            f_mm = self.camera.focal_length_mm
            frac_h = height_m / depth * f_mm / self.camera.sensor_height_mm
            frac_w = 2.0 * max(half_len, half_wid) / depth * f_mm / self.camera.sensor_width_mm
            if frac_h > self.max_fraction or frac_w > 1.25 * self.max_fraction:  # fills the frame
                continue
            yaw = yaw_fn()
            fp = _Footprint(x, z, half_len, half_wid, yaw)
            if any(fp.overlaps(t) for t in self.taken):
                continue
            self.taken.append(fp)
            return x, y, z, yaw
        return None

    def reserve(self, x, z, half_len, half_wid, yaw) -> bool:
        fp = _Footprint(x, z, half_len, half_wid, yaw)
        if any(fp.overlaps(t) for t in self.taken):
            return False
        self.taken.append(fp)
        return True


# --------------------------------------------------------------------------- scene sampling
def _sample_street(rng, cfg) -> Street:
    lanes = _count(rng, cfg["lanes"])
    lane_w = _u(rng, cfg["lane_width_m"])
    asphalt = _jitter(rng, (0.075, 0.075, 0.08), 0.15)
    centre = "dashed_white" if lanes > 1 else "none"
    if lanes > 1 and rng.uniform() < 0.35:
        centre = "double_yellow" if rng.uniform() < 0.6 else "solid_white"
    crosswalk = None
    if rng.uniform() < cfg["crosswalk_probability"]:
        crosswalk = float(rng.uniform(8.0, 40.0))
    side = _jitter(rng, srgb_to_linear((0.62, 0.61, 0.58)), 0.12)
    return Street(
        lanes=lanes, lane_width_m=lane_w, sidewalk_width_m=_u(rng, cfg["sidewalk_width_m"]),
        curb_height_m=_u(rng, cfg["curb_height_m"]), length_m=float(cfg["length_m"]),
        z_start_m=-0.3 * float(cfg["length_m"]), center_line=centre, crosswalk_z_m=crosswalk,
        materials={
            "asphalt": Material("matte", asphalt),
            "marking": Material("matte", _jitter(rng, (0.62, 0.62, 0.6), 0.05)),
            "marking_yellow": Material("matte", _jitter(rng, (0.62, 0.42, 0.04), 0.05)),
            "sidewalk": Material("matte", side),
            "curb": Material("matte", _jitter(rng, side, 0.1)),
            "ground": Material("matte", _jitter(rng, (0.05, 0.07, 0.03), 0.2)),
        },
    )


def _sample_lighting_base(rng, cfg) -> dict:
    kind = _choose(rng, cfg["kinds"])
    az = _u(rng, cfg["sun_azimuth_deg"])
    turb = _u(rng, cfg["turbidity"])
    if kind == "sunsky":
        elev = _u(rng, cfg["sun_elevation_deg"])
        sky_lux = skymod.clear_sky_diffuse_lux(elev, turb)
        sun = tuple(float(v) for v in skymod.sun_irradiance(elev, turb))
        model = "clear"
    elif kind == "overcast":
        elev = _u(rng, [max(cfg["sun_elevation_deg"][0], 5.0), max(cfg["sun_elevation_deg"][1], 5.0)])
        sky_lux = _u(rng, cfg["overcast_illuminance_lux"], log=True)
        sun = (0.0, 0.0, 0.0)
        model = "overcast"
    else:
        elev = -18.0
        lum = _u(rng, cfg["night_sky_luminance_cd_m2"], log=True)
        sky_lux = math.pi * lum * 0.85  # a near-uniform sky: E ~ pi L
        sun = (0.0, 0.0, 0.0)
        model = "night"
    return {"kind": kind, "sky_model": model, "sun_elevation_deg": float(elev),
            "sun_azimuth_deg": float(az % 360.0), "turbidity": float(turb),
            "sky_illuminance_lux": float(sky_lux), "sun_irradiance": sun}


def _sample_camera(rng, cfg, street: Street) -> CameraSpec:
    mode = _choose(rng, cfg["modes"])
    up = (0.0, 1.0, 0.0)
    if mode == "car_mounted":
        c = cfg["car_mounted"]
        lanes = [i for i in range(street.lanes) if street.lane_heading_sign(i) > 0]
        lane = lanes[int(rng.integers(len(lanes)))]
        x = street.lane_centre_x(lane) + float(rng.normal(0.0, 0.2))
        pos = np.array([x, _u(rng, c["height_m"]), 0.0])
        yaw = math.radians(_u(rng, c["yaw_deg"]))
        pitch = math.radians(_u(rng, c["pitch_deg"]))
        fwd = np.array([math.sin(yaw) * math.cos(pitch), math.sin(pitch),
                        math.cos(yaw) * math.cos(pitch)])
        roll = 0.0
    else:
        c = cfg["handheld"]
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        along = 1.0 if rng.uniform() < 0.75 else -1.0
        sw = street.sidewalk_width_m
        x = side * (street.road_width_m / 2 + rng.uniform(0.3, max(0.35, sw - 0.3)))
        pos = np.array([x, street.curb_height_m + _u(rng, c["height_m"]), 0.0])
        yaw = math.radians(_u(rng, c["yaw_deg"]))
        pitch = math.radians(_u(rng, c["pitch_deg"]))
        # Turn from the street axis towards the road (towards -side in x).
        fwd = np.array([-side * math.sin(yaw) * math.cos(pitch), math.sin(pitch),
                        along * math.cos(yaw) * math.cos(pitch)])
        roll = math.radians(_u(rng, c["roll_deg"]))
    fwd /= np.linalg.norm(fwd)
    if roll:
        right = np.cross(fwd, np.array(up))
        right /= np.linalg.norm(right)
        true_up = np.cross(right, fwd)
        up_v = true_up * math.cos(roll) + right * math.sin(roll)
        up = tuple(float(v) for v in up_v)
    return CameraSpec(
        focal_length_mm=_u(rng, cfg["focal_length_mm"]),
        sensor_width_mm=float(cfg["sensor_width_mm"]),
        sensor_height_mm=float(cfg["sensor_height_mm"]),
        f_number=_u(rng, cfg["f_number"], log=True),
        focus_distance_m=10.0,  # set once the objects are known
        exposure_time_s=_u(rng, cfg["exposure_time_s"], log=True),
        position_m=tuple(float(v) for v in pos),
        look_at_m=tuple(float(v) for v in pos + 10.0 * fwd),
        up=up, mode=mode,
    )


def sample_scene(config: Mapping, rng: np.random.Generator, *, seed: int | None = None) -> Scene:
    """Sample one street scene from a validated config (see :func:`load_scene_config`).

    Every random choice comes from ``rng`` in a fixed order. ``seed`` is only recorded
    (``Scene.seed``; the CLI passes the seed it made ``rng`` from); when None an integer
    is drawn from ``rng`` so every scene carries a render seed.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator")
    if seed is None:
        seed = int(rng.integers(0, 2**31 - 1))
    cfg_o, cfg_s, cfg_l, cfg_c = (config[k] for k in ("objects", "street", "lighting", "camera"))
    street = _sample_street(rng, cfg_s)
    light = _sample_lighting_base(rng, cfg_l)
    camera = _sample_camera(rng, cfg_c, street)
    placer = _Placer(rng, camera, int(cfg_o["placement_tries"]), float(cfg_o["in_view_margin"]),
                     float(cfg_o["max_frame_fraction"]))
    lamps_on = light["kind"] == "night" or (
        light["sky_illuminance_lux"] + skymod.illuminance_lux(light["sun_irradiance"])
        * max(math.sin(math.radians(light["sun_elevation_deg"])), 0.0)
        < cfg_l["lamps_on_below_lux"])
    night = light["kind"] == "night" or lamps_on

    # Luminance of car lamps and lit windows: one value per scene (cd/m^2).
    car_lights = (
        tuple(float(v) for v in radiance_from_luminance(float(rng.uniform(3e4, 8e4)), (1.0, 0.97, 0.92))),
        tuple(float(v) for v in radiance_from_luminance(float(rng.uniform(300.0, 1500.0)), (1.0, 0.08, 0.05))),
    )
    window_em = tuple(float(v) for v in radiance_from_luminance(float(rng.uniform(5.0, 40.0)), (1.0, 0.85, 0.6)))
    objects: list[SceneObject] = []
    spots: list[SpotLight] = []
    next_id = [1]

    def new_id() -> int:
        i = next_id[0]
        next_id[0] += 1
        return i

    half_road = street.road_width_m / 2
    curb = street.curb_height_m
    cam = np.asarray(camera.position_m)
    z_lo = max(street.z_start_m + 5.0, cam[2] - 200.0)
    z_hi = min(street.z_start_m + street.length_m - 5.0, cam[2] + 200.0)

    def ground_y(x: float) -> float:
        return curb if abs(x) > half_road else 0.0

    def zs():
        return float(rng.uniform(z_lo, z_hi))

    # Cars.
    co = cfg_o["car"]
    for _ in range(_count(rng, co["count"])):
        style = _choose(rng, co["styles"])
        params = _sample_car(rng, co, style)
        moving = rng.uniform() < co["moving_fraction"]
        L, W = params["length_m"], params["width_m"]
        if moving:
            lane = int(rng.integers(street.lanes))
            sign = street.lane_heading_sign(lane)

            def sxz(lane=lane):
                return street.lane_centre_x(lane) + float(rng.normal(0.0, 0.15)), zs()
        else:
            side = 1.0 if rng.uniform() < 0.5 else -1.0
            lane = 0 if side < 0 else street.lanes - 1
            sign = street.lane_heading_sign(lane)

            def sxz(side=side, W=W):
                return side * (half_road - W / 2 - rng.uniform(0.15, 0.45)), zs()
        spot = placer.place(sxz, L / 2 + 0.4, W / 2 + 0.2,
                            lambda sign=sign: (0.0 if sign > 0 else 180.0) + float(rng.normal(0.0, 1.5)),
                            params["height_m"], lambda x: 0.0, co["distance_m"])
        if spot is None:
            continue
        x, y, z, yaw = spot
        lights_on = night and (moving or rng.uniform() < cfg_l["parked_lights_on_fraction"])
        params["lights_on"] = bool(lights_on)
        speed = _u(rng, co["speed_m_s"]) if moving else 0.0
        a = math.radians(yaw)
        vel = (speed * math.sin(a), 0.0, speed * math.cos(a))
        oid = new_id()
        objects.append(SceneObject(oid, "car", "car", Pose((x, y, z), yaw), vel, params,
                                   _car_materials(rng, car_lights if lights_on else None)))
        if lights_on:
            cd = _u(rng, cfg_l["headlight_intensity_cd"], log=True)
            inten = tuple(float(v) for v in radiance_from_luminance(cd, (1.0, 0.97, 0.92)))
            fwd = np.array([math.sin(a), 0.0, math.cos(a)])
            side_v = np.array([math.cos(a), 0.0, -math.sin(a)])
            d = fwd * math.cos(math.radians(4.0)) + np.array([0.0, -math.sin(math.radians(4.0)), 0.0])
            for s in (-1.0, 1.0):
                p = np.array([x, 0.0, z]) + fwd * (L / 2 + 0.05) + side_v * s * (W / 2 - 0.3)
                p[1] = 0.62 + params["clearance_m"] * 0.5
                spots.append(SpotLight(tuple(float(v) for v in p), tuple(float(v) for v in d),
                                       inten, float(cd), 35.0, 20.0, oid))

    # Bicycles (with riders, placed before pedestrians so lanes stay free for them).
    bo = cfg_o["bicycle"]
    po = cfg_o["person"]
    for _ in range(_count(rng, bo["count"])):
        params = _sample_bicycle(rng)
        ridden = rng.uniform() < bo["ridden_fraction"]
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        if ridden:
            lane = 0 if side < 0 else street.lanes - 1
            sign = street.lane_heading_sign(lane)

            def sxz(side=side):
                return side * (half_road - rng.uniform(0.5, 1.1)), zs()

            def yawf(sign=sign):
                return (0.0 if sign > 0 else 180.0) + float(rng.normal(0.0, 4.0))
        else:
            def sxz(side=side):
                return side * (half_road + rng.uniform(0.4, max(0.45, street.sidewalk_width_m - 0.4))), zs()

            def yawf():
                return float(rng.choice([0.0, 180.0, 90.0, -90.0])) + float(rng.normal(0.0, 10.0))
        spot = placer.place(sxz, params["wheelbase_m"] / 2 + 0.45, 0.35, yawf,
                            1.1 if not ridden else 1.6, ground_y, bo["distance_m"])
        if spot is None:
            continue
        x, y, z, yaw = spot
        speed = _u(rng, bo["speed_m_s"]) if ridden else 0.0
        a = math.radians(yaw)
        vel = (speed * math.sin(a), 0.0, speed * math.cos(a))
        bid = new_id()
        objects.append(SceneObject(bid, "bicycle", "bicycle", Pose((x, y, z), yaw), vel,
                                   params, _bicycle_materials(rng)))
        if ridden:
            h = _u(rng, po["height_m"])
            pparams = _sample_person(rng, h, "riding")
            pparams["bicycle"] = {k: params[k] for k in (
                "wheel_radius_m", "wheelbase_m", "seat_height_m", "bar_height_m",
                "bar_width_m", "crank_phase", "frame")}
            objects.append(SceneObject(new_id(), "person", "person", Pose((x, y, z), yaw), vel,
                                       pparams, _person_materials(rng), rides=bid))

    # Pedestrians.
    for _ in range(_count(rng, po["count"])):
        h = _u(rng, po["height_m"])
        walking = rng.uniform() < po["walking_fraction"]
        crossing = rng.uniform() < po["crossing_fraction"]
        params = _sample_person(rng, h, "walking" if walking else "standing")
        if crossing:
            def sxz():
                return float(rng.uniform(-half_road + 0.5, half_road - 0.5)), zs()

            def yawf():
                return float(rng.choice([90.0, -90.0])) + float(rng.normal(0.0, 12.0))
        else:
            def sxz():
                s = 1.0 if rng.uniform() < 0.5 else -1.0
                return s * (half_road + rng.uniform(0.35, max(0.4, street.sidewalk_width_m - 0.35))), zs()

            def yawf():
                if rng.uniform() < 0.7:
                    return float(rng.choice([0.0, 180.0])) + float(rng.normal(0.0, 10.0))
                return float(rng.uniform(-180.0, 180.0))
        spot = placer.place(sxz, 0.35, 0.35, yawf, h, ground_y, po["distance_m"])
        if spot is None:
            continue
        x, y, z, yaw = spot
        speed = _u(rng, po["speed_m_s"]) if walking else 0.0
        a = math.radians(yaw)
        vel = (speed * math.sin(a), 0.0, speed * math.cos(a))
        objects.append(SceneObject(new_id(), "person", "person", Pose((x, y, z), yaw), vel,
                                   params, _person_materials(rng)))

    # Street lamps (distractors; emitting when lamps are on).
    lamp_lux = None
    spacing = _u(rng, cfg_l["lamp_spacing_m"])
    lamp_h = _u(rng, cfg_l["lamp_height_m"])
    lamp_cd = _u(rng, cfg_l["lamp_intensity_cd"], log=True)
    lamp_col = (1.0, 0.93, 0.82) if rng.uniform() < 0.6 else (1.0, 0.68, 0.32)  # LED / sodium
    head_area = 0.55 * 0.22
    lamp_em = tuple(float(v) for v in radiance_from_luminance(lamp_cd / head_area, lamp_col))
    for side in (-1.0, 1.0):
        z0 = float(rng.uniform(0.0, spacing))
        arm = float(rng.uniform(1.0, 2.2))
        for k in range(int((z_hi - z_lo) / spacing) + 1):
            z = z_lo + z0 + k * spacing
            if z > z_hi or abs(z - cam[2]) > 150.0:
                continue
            x = side * (half_road + 0.45)
            if not placer.reserve(x, z, 0.3, 0.3, 0.0):
                continue
            mat_head = Material("lamp", (0.8, 0.8, 0.75), lamp_em if lamps_on else None) \
                if lamps_on else Material("plastic", (0.7, 0.7, 0.68))
            objects.append(SceneObject(
                new_id(), None, "street_lamp", Pose((x, curb, z), 90.0 if side < 0 else -90.0),
                params={"height_m": lamp_h, "arm_m": arm, "radius_m": 0.07,
                        "head_size_m": [0.55, 0.12, 0.22]},
                materials={"pole": Material("metal", (0.32, 0.33, 0.34)),
                           "head": Material("plastic", (0.25, 0.25, 0.26)),
                           "lens": mat_head}))
    if lamps_on:
        lamp_lux = lamp_cd / lamp_h ** 2

    # Distractors on the sidewalks.
    dist = cfg_o["distractors"]

    def sidewalk_xz():
        s = 1.0 if rng.uniform() < 0.5 else -1.0
        return s * (half_road + rng.uniform(0.3, max(0.35, street.sidewalk_width_m - 0.2))), zs()

    for _ in range(_count(rng, dist["poles"])):
        params = {"height_m": float(rng.uniform(2.2, 4.0)), "radius_m": float(rng.uniform(0.03, 0.08)),
                  "sign": bool(rng.uniform() < 0.6),
                  "sign_size_m": [float(rng.uniform(0.4, 0.8)), float(rng.uniform(0.4, 0.8))]}
        spot = placer.place(sidewalk_xz, 0.25, 0.25, lambda: float(rng.uniform(-180, 180)),
                            params["height_m"], ground_y, [1.0, 120.0])
        if spot is None:
            continue
        x, y, z, yaw = spot
        objects.append(SceneObject(new_id(), None, "pole", Pose((x, y, z), yaw), params=params,
                                   materials={"pole": Material("metal", _jitter(rng, (0.35, 0.36, 0.37), 0.2)),
                                              "sign": Material("plastic", _hsv(rng.uniform(), rng.uniform(0.3, 1.0), rng.uniform(0.4, 0.95)))}))
    for _ in range(_count(rng, dist["boxes"])):
        shape = "cylinder" if rng.uniform() < 0.4 else "box"
        size = [float(rng.uniform(0.4, 1.2)), float(rng.uniform(0.5, 1.4)), float(rng.uniform(0.4, 1.2))]
        spot = placer.place(sidewalk_xz, size[2] / 2 + 0.1, size[0] / 2 + 0.1,
                            lambda: float(rng.uniform(-180, 180)), size[1], ground_y, [1.0, 100.0])
        if spot is None:
            continue
        x, y, z, yaw = spot
        col = _hsv(rng.uniform(), rng.uniform(0.0, 0.8), rng.uniform(0.15, 0.8))
        objects.append(SceneObject(new_id(), None, "box", Pose((x, y, z), yaw),
                                   params={"size_m": size, "shape": shape},
                                   materials={"surface": Material("plastic" if rng.uniform() < 0.5 else "matte", col)}))
    for _ in range(_count(rng, dist["vegetation"])):
        tree = rng.uniform() < 0.5
        r = float(rng.uniform(1.2, 2.8) if tree else rng.uniform(0.4, 1.1))
        params = {"tree": bool(tree), "radius_m": r,
                  "trunk_height_m": float(rng.uniform(1.8, 3.5)) if tree else 0.0,
                  "squash": float(rng.uniform(0.6, 1.0)),
                  "bumps": [[float(v) for v in rng.normal(0.0, 1.0, 3)] + [float(rng.uniform(0.05, 0.25))]
                            for _ in range(8)]}
        spot = placer.place(sidewalk_xz, 0.3 if tree else r, 0.3 if tree else r,
                            lambda: float(rng.uniform(-180, 180)), 2 * r, ground_y, [2.0, 120.0])
        if spot is None:
            continue
        x, y, z, yaw = spot
        objects.append(SceneObject(new_id(), None, "vegetation", Pose((x, y, z), yaw), params=params,
                                   materials={"leaves": Material("matte", _jitter(rng, (0.045, 0.09, 0.025), 0.25)),
                                              "trunk": Material("matte", _jitter(rng, (0.08, 0.05, 0.03), 0.2))}))

    # Buildings: a row of blocks behind each sidewalk.
    for side in (-1.0, 1.0):
        n = _count(rng, dist["buildings_per_side"])
        z = cam[2] - float(rng.uniform(10.0, 40.0))
        for _ in range(n):
            w = float(rng.uniform(8.0, 25.0))
            depth = float(rng.uniform(8.0, 16.0))
            hgt = _u(rng, cfg_s["building_height_m"])
            setback = _u(rng, cfg_s["building_setback_m"])
            x = side * (half_road + street.sidewalk_width_m + setback + depth / 2)
            zc = z + w / 2
            z += w + float(rng.uniform(0.0, 6.0))
            if zc - w / 2 > z_hi:
                break
            facade = _hsv(rng.uniform(0.0, 0.15), rng.uniform(0.05, 0.45), rng.uniform(0.35, 0.85)) \
                if rng.uniform() < 0.7 else _jitter(rng, srgb_to_linear((0.55, 0.55, 0.55)), 0.2)
            lit = bool(night)
            win_em = window_em if lit else None
            objects.append(SceneObject(
                new_id(), None, "building", Pose((x, curb, zc), 90.0 if side < 0 else -90.0),
                params={"width_m": w, "depth_m": depth, "height_m": hgt,
                        "floor_height_m": float(rng.uniform(2.8, 3.6)),
                        "window_frac": [float(rng.uniform(0.35, 0.65)), float(rng.uniform(0.4, 0.65))],
                        "bay_m": float(rng.uniform(2.0, 3.5)),
                        "lit_fraction": float(rng.uniform(0.1, 0.5)) if lit else 0.0,
                        "lit_pattern": int(rng.integers(0, 2**31 - 1))},
                materials={"facade": Material("matte", facade),
                           "window": Material("window", _jitter(rng, (0.02, 0.025, 0.03), 0.2)),
                           "window_lit": Material("lamp", (0.7, 0.6, 0.45), win_em) if lit
                           else Material("window", (0.02, 0.025, 0.03)),
                           "roof": Material("matte", _jitter(rng, (0.15, 0.15, 0.15), 0.2))}))

    # Focus: on a target (nearest or random), else a sampled distance.
    targets = [o for o in objects if o.cls is not None]
    f, _, _ = camera.frame()
    if targets and rng.uniform() < cfg_c["focus_on_object_fraction"]:
        depths = []
        for o in targets:
            h = o.params.get("height_m", 1.2)
            p = np.asarray(o.pose.position_m) + np.array([0.0, 0.5 * h, 0.0])
            depths.append(float((p - cam) @ f))
        depths = [d for d in depths if d > 0.5]
        focus = (min(depths) if rng.uniform() < 0.6 else float(rng.choice(depths))) if depths \
            else _u(rng, cfg_c["focus_distance_m"], log=True)
    else:
        focus = _u(rng, cfg_c["focus_distance_m"], log=True)
    camera = dataclasses.replace(camera, focus_distance_m=float(max(focus, 0.3)))

    lighting = Lighting(lamps_on=bool(lamps_on), lamp_illuminance_lux=lamp_lux,
                        spots=tuple(spots), **light)
    return Scene(objects=tuple(objects), street=street, lighting=lighting, camera=camera,
                 seed=int(seed))


def make_street(**changes) -> Street:
    """A plain two-lane street with default materials (hand-built scenes, tests)."""
    s = Street(materials={
        "asphalt": Material("matte", (0.08, 0.08, 0.085)),
        "marking": Material("matte", (0.62, 0.62, 0.6)),
        "marking_yellow": Material("matte", (0.62, 0.42, 0.04)),
        "sidewalk": Material("matte", (0.33, 0.32, 0.3)),
        "curb": Material("matte", (0.36, 0.35, 0.33)),
        "ground": Material("matte", (0.05, 0.07, 0.03)),
    })
    return dataclasses.replace(s, **changes)


def make_daylight(sun_elevation_deg: float = 60.0, sun_azimuth_deg: float = 30.0,
                  turbidity: float = 3.0, sky: bool = True) -> Lighting:
    """Clear-sky daylight (sun + sky) for hand-built scenes (tests, calibration)."""
    sun = tuple(float(v) for v in skymod.sun_irradiance(sun_elevation_deg, turbidity))
    return Lighting(kind="sunsky", sky_model="clear", sun_elevation_deg=sun_elevation_deg,
                    sun_azimuth_deg=sun_azimuth_deg, turbidity=turbidity,
                    sky_illuminance_lux=skymod.clear_sky_diffuse_lux(sun_elevation_deg, turbidity)
                    if sky else 0.0,
                    sun_irradiance=sun)  # type: ignore[arg-type]


__all__ = [
    "CAMERA_MODES",
    "CLASSES",
    "K_LUMINANCE",
    "LIGHTING_KINDS",
    "MATERIAL_KINDS",
    "OWN_SECTIONS",
    "SCHEMA",
    "CameraSpec",
    "Lighting",
    "Material",
    "Pose",
    "Scene",
    "SceneObject",
    "SpotLight",
    "Street",
    "default_config",
    "load_scene_config",
    "make_daylight",
    "make_street",
    "sample_scene",
    "srgb_to_linear",
    "validate_config",
]
