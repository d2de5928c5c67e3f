"""Street scenes as plain data (no sampling, no Mitsuba): what one image shows.

A :class:`Scene` holds everything needed to render one image: the objects (cars, persons,
bicycles and distractors, each with a 1-based instance id, class, pose, velocity, shape
parameters and materials), the street, the lighting and the camera (:class:`CameraSpec`,
physical units). It is JSON-able (:meth:`Scene.to_dict` / :meth:`Scene.from_dict`); a
render backend (:class:`synth.render.backend.RenderBackend`, for instance the Mitsuba one in
:mod:`synth.render`) reads it.

World frame: metres, ``y`` up, the street runs along ``z``, the camera starts near
``z = 0``. Object frames: origin on the ground below the object's centre, ``+z`` local is
the heading (``yaw_deg = 0`` faces ``+z``, ``90`` faces ``+x``), ``y`` up.

>>> scene = Scene(objects=(), street=make_street(), lighting=make_daylight(),
...               camera=CameraSpec(focal_length_mm=35.0))
>>> Scene.from_dict(scene.to_dict()) == scene
True
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from . import sky as skymod
from .config import TEXTURE_ATLAS_SIZES, is_finite_number

CLASSES = ("car", "person", "bicycle")
LIGHTING_KINDS = ("sunsky", "overcast", "night")
CAMERA_MODES = ("car_mounted", "handheld")
CAR_STYLES = ("sedan", "suv", "van")
#: BSDF families the renderer knows (see docs/rendering.md for what each is).
MATERIAL_KINDS = (
    "paint", "paint_metallic", "paint_matte", "glass", "window", "rubber", "plastic",
    "metal", "chrome", "cloth", "skin", "matte", "lamp",
)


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
    """Object pose at mid-exposure: ground contact point (m), heading (deg), and the tilt
    of a vehicle standing on a sloped street (:mod:`synth.scene.terrain`): pitch (deg,
    nose up) and roll (deg, left side up); a zero pitch or roll is left out of
    :meth:`Scene.to_dict`."""

    position_m: tuple[float, float, float]
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    roll_deg: float = 0.0

    def heading(self) -> np.ndarray:
        a = math.radians(self.yaw_deg)
        return np.array([math.sin(a), 0.0, math.cos(a)])


@dataclass(frozen=True)
class SceneObject:
    """One object. ``cls`` is a target class or None (distractor); ``asset`` names the
    mesh builder in :mod:`synth.render.assets` and ``params`` its shape parameters; ``materials``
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
    #: A cloud layer in the sky map (``{"seed", "cover"}``, :mod:`synth.scene.clouds`), or
    #: None: a clear sky (and then left out of :meth:`Scene.to_dict`).
    clouds: dict | None = None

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
    #: Street context (:mod:`synth.scene.context`): the cross street, crosswalks and
    #: parking bays as plain data; empty for a straight street without them (and then
    #: left out of :meth:`Scene.to_dict`, so scenes without context keep their bytes).
    layout: dict = field(default_factory=dict)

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
            if not is_finite_number(v) or not lo <= v <= hi:
                raise InputError(f"camera {name} = {v!r} is impossible; allowed: a number "
                                 f"in [{lo:g}, {hi:g}]")
        for name in ("position_m", "look_at_m", "up"):
            v = getattr(self, name)
            if len(v) != 3 or not all(is_finite_number(a) for a in v):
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
    #: ``{"atlas_size": S, "seed": int}`` for a textured scene (the seed of the one
    #: generator its tiles are drawn from, drawn last by the sampler); None: flat colours
    #: (and then absent from :meth:`to_dict`, so flat scenes keep their bytes).
    textures: dict | None = None

    def __post_init__(self):
        ids = [o.id for o in self.objects]
        if len(set(ids)) != len(ids):
            raise InputError("scene object ids must be unique")
        tx = self.textures
        if tx is not None and (not isinstance(tx, Mapping) or set(tx) != {"atlas_size", "seed"}
                               or tx["atlas_size"] not in TEXTURE_ATLAS_SIZES
                               or not isinstance(tx["seed"], int) or tx["seed"] < 0):
            raise InputError(f"scene textures {tx!r} must be {{'atlas_size': one of "
                             f"{TEXTURE_ATLAS_SIZES}, 'seed': an integer >= 0}}")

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
        """JSON-able dict (lists for tuples); :meth:`from_dict` inverts it exactly. A flat
        scene has no ``textures`` key, and a street without a layout no ``layout`` key (scenes
        without textures or street context serialise as they did before them)."""
        d = _jsonable(dataclasses.asdict(self))
        if d.get("textures") is None:
            d.pop("textures", None)
        if not d["street"]["layout"]:
            del d["street"]["layout"]
        if d["lighting"].get("clouds") is None:
            d["lighting"].pop("clouds", None)
        for o in d["objects"]:
            for tilt in ("pitch_deg", "roll_deg"):
                if not o["pose"].get(tilt):
                    o["pose"].pop(tilt, None)
        return d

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
        """Small dict for meta files: lighting, illuminance (lux), counts per class and,
        when library models are in the scene, their asset ids (``library_assets``)."""
        counts = {c: 0 for c in CLASSES}
        distractors = 0
        for o in self.objects:
            if o.cls is None:
                distractors += 1
            else:
                counts[o.cls] += 1
        lt = self.lighting
        library = sorted({str(o.params["asset_id"]) for o in self.objects if o.asset == "library"})
        extra = {"library_assets": library} if library else {}  # absent: all procedural
        if self.textures is not None:
            extra["texture_atlas_size"] = self.textures["atlas_size"]
        if lt.clouds is not None:  # absent: a clear sky
            extra["cloud_cover"] = lt.clouds["cover"]
        if self.street.layout.get("grade"):  # absent: a flat street
            extra["street_grade"] = self.street.layout["grade"]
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
            **extra,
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
            pose=Pose(_t3(o["pose"]["position_m"]), float(o["pose"]["yaw_deg"]),
                      float(o["pose"].get("pitch_deg", 0.0)),
                      float(o["pose"].get("roll_deg", 0.0))),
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
        layout=_jsonable(s.get("layout", {})),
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
        clouds=None if lt.get("clouds") is None else {
            "seed": int(lt["clouds"]["seed"]), "cover": float(lt["clouds"]["cover"])},
    )
    c = dict(d["camera"])
    for k in ("position_m", "look_at_m", "up"):
        c[k] = _t3(c[k])
    camera = CameraSpec(**c)
    seed = d.get("seed")
    tx = d.get("textures")
    textures = None if tx is None else {"atlas_size": int(tx["atlas_size"]), "seed": int(tx["seed"])}
    return Scene(objects=tuple(objs), street=street, lighting=lighting, camera=camera,
                 seed=None if seed is None else int(seed), textures=textures)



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
