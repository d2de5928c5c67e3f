"""Seeded sampling of a street scene from a validated config (no Mitsuba here).

:func:`sample_scene` draws every random choice from ONE ``numpy.random.Generator`` that
the caller passes in, in a fixed order: the street, the sun and sky, the camera, then the
objects (cars, bicycles with their riders, pedestrians, street lamps, sidewalk
distractors, buildings), the focus distance and last, when the config's ``textures`` are
enabled, the seed of the scene's texture tiles. A config with a ``context`` section
(:mod:`synth.scene.context`) draws the street's layout after the camera and places the
street furniture, parked rows and bike racks before the cars; without it nothing of that
is drawn. Its optional ``clouds`` and ``slope`` subsections draw after everything else
(the sky's cloud layer, :mod:`synth.scene.clouds`; the street's grade, which lifts the
flat scene onto the slope, :mod:`synth.scene.terrain`), so a cloudy or sloped scene is
its clear, flat scene with clouds or on a slope. Same config + same seed gives the
same scene (and, through the renderer, the same bytes). Changing the order of any draw
changes the scenes of every dataset ``synth generate`` makes.

>>> from synth.scene.config import load_scene_config
>>> cfg = load_scene_config()
>>> a = sample_scene(cfg, np.random.default_rng(7), seed=7)
>>> b = sample_scene(cfg, np.random.default_rng(7), seed=7)
>>> a == b and a.seed == 7 and len(a.targets()) > 0
True
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping

import numpy as np

from ..errors import InputError
from ..units import radiance_from_luminance
from . import sky as skymod
from .builder import SceneBuilder, velocity_m_s
from .config import library_requested
from .clouds import sample_clouds
from .context import add_context, crossing_sampler, sample_layout, surface_y
from .data import CameraSpec, Lighting, Material, Pose, Scene, SceneObject, SpotLight, Street
from .distractors import add_buildings, add_sidewalk_distractors, add_street_lamps
from .mix import ModelSource, model_params
from .terrain import apply_slope, sample_grade
from .objects import (
    bicycle_materials,
    car_materials,
    choose_weighted,
    count_in,
    jitter_color,
    person_materials,
    sample_bicycle_shape,
    sample_car_shape,
    sample_person_shape,
    srgb_to_linear,
    uniform_in,
)
from .placement import Placer


# --------------------------------------------------------------------------- street, sky, camera
def _sample_street(rng: np.random.Generator, street_cfg: Mapping) -> Street:
    lanes = count_in(rng, street_cfg["lanes"])
    lane_width_m = uniform_in(rng, street_cfg["lane_width_m"])
    asphalt = jitter_color(rng, (0.075, 0.075, 0.08), 0.15)
    centre_line = "dashed_white" if lanes > 1 else "none"
    if lanes > 1 and rng.uniform() < 0.35:
        centre_line = "double_yellow" if rng.uniform() < 0.6 else "solid_white"
    crosswalk_z_m = None
    if rng.uniform() < street_cfg["crosswalk_probability"]:
        crosswalk_z_m = float(rng.uniform(8.0, 40.0))
    sidewalk = jitter_color(rng, srgb_to_linear((0.62, 0.61, 0.58)), 0.12)
    return Street(
        lanes=lanes, lane_width_m=lane_width_m,
        sidewalk_width_m=uniform_in(rng, street_cfg["sidewalk_width_m"]),
        curb_height_m=uniform_in(rng, street_cfg["curb_height_m"]),
        length_m=float(street_cfg["length_m"]),
        z_start_m=-0.3 * float(street_cfg["length_m"]), center_line=centre_line,
        crosswalk_z_m=crosswalk_z_m,
        materials={
            "asphalt": Material("matte", asphalt),
            "marking": Material("matte", jitter_color(rng, (0.62, 0.62, 0.6), 0.05)),
            "marking_yellow": Material("matte", jitter_color(rng, (0.62, 0.42, 0.04), 0.05)),
            "sidewalk": Material("matte", sidewalk),
            "curb": Material("matte", jitter_color(rng, sidewalk, 0.1)),
            "ground": Material("matte", jitter_color(rng, (0.05, 0.07, 0.03), 0.2)),
        },
    )


def _sample_sun_and_sky(rng: np.random.Generator, lighting_cfg: Mapping) -> dict:
    """The :class:`Lighting` fields of the sun and sky (lamps and headlights come later)."""
    kind = choose_weighted(rng, lighting_cfg["kinds"])
    azimuth_deg = uniform_in(rng, lighting_cfg["sun_azimuth_deg"])
    turbidity = uniform_in(rng, lighting_cfg["turbidity"])
    elevation_range = lighting_cfg["sun_elevation_deg"]
    if kind == "sunsky":
        elevation_deg = uniform_in(rng, elevation_range)
        sky_lux = skymod.clear_sky_diffuse_lux(elevation_deg, turbidity)
        sun = tuple(float(v) for v in skymod.sun_irradiance(elevation_deg, turbidity))
        sky_model = "clear"
    elif kind == "overcast":
        elevation_deg = uniform_in(rng, [max(elevation_range[0], 5.0),
                                         max(elevation_range[1], 5.0)])
        sky_lux = uniform_in(rng, lighting_cfg["overcast_illuminance_lux"], log=True)
        sun = (0.0, 0.0, 0.0)
        sky_model = "overcast"
    else:
        elevation_deg = -18.0
        sky_luminance = uniform_in(rng, lighting_cfg["night_sky_luminance_cd_m2"], log=True)
        sky_lux = math.pi * sky_luminance * 0.85  # a near-uniform sky: E ~ pi L
        sun = (0.0, 0.0, 0.0)
        sky_model = "night"
    return {"kind": kind, "sky_model": sky_model, "sun_elevation_deg": float(elevation_deg),
            "sun_azimuth_deg": float(azimuth_deg % 360.0), "turbidity": float(turbidity),
            "sky_illuminance_lux": float(sky_lux), "sun_irradiance": sun}


def _sample_camera_pose(rng: np.random.Generator, camera_cfg: Mapping, mode: str,
                        street: Street) -> tuple[np.ndarray, np.ndarray, float]:
    """``(position, forward, roll_rad)``: on the car's roof in a lane driving towards
    +z, or in a pedestrian's hand on a sidewalk, turned towards the road."""
    if mode == "car_mounted":
        pose_cfg = camera_cfg["car_mounted"]
        lanes = [i for i in range(street.lanes) if street.lane_heading_sign(i) > 0]
        lane = lanes[int(rng.integers(len(lanes)))]
        x = street.lane_centre_x(lane) + float(rng.normal(0.0, 0.2))
        position = np.array([x, uniform_in(rng, pose_cfg["height_m"]), 0.0])
        yaw = math.radians(uniform_in(rng, pose_cfg["yaw_deg"]))
        pitch = math.radians(uniform_in(rng, pose_cfg["pitch_deg"]))
        forward = np.array([math.sin(yaw) * math.cos(pitch), math.sin(pitch),
                            math.cos(yaw) * math.cos(pitch)])
        return position, forward, 0.0
    pose_cfg = camera_cfg["handheld"]
    side = 1.0 if rng.uniform() < 0.5 else -1.0
    along = 1.0 if rng.uniform() < 0.75 else -1.0
    sidewalk_m = street.sidewalk_width_m
    x = side * (street.road_width_m / 2 + rng.uniform(0.3, max(0.35, sidewalk_m - 0.3)))
    position = np.array([x, street.curb_height_m + uniform_in(rng, pose_cfg["height_m"]), 0.0])
    yaw = math.radians(uniform_in(rng, pose_cfg["yaw_deg"]))
    pitch = math.radians(uniform_in(rng, pose_cfg["pitch_deg"]))
    # Turn from the street axis towards the road (towards -side in x).
    forward = np.array([-side * math.sin(yaw) * math.cos(pitch), math.sin(pitch),
                        along * math.cos(yaw) * math.cos(pitch)])
    return position, forward, math.radians(uniform_in(rng, pose_cfg["roll_deg"]))


def _sample_camera(rng: np.random.Generator, camera_cfg: Mapping, street: Street) -> CameraSpec:
    mode = choose_weighted(rng, camera_cfg["modes"])
    up = (0.0, 1.0, 0.0)
    position, forward, roll = _sample_camera_pose(rng, camera_cfg, mode, street)
    forward /= np.linalg.norm(forward)
    if roll:
        right = np.cross(forward, np.array(up))
        right /= np.linalg.norm(right)
        true_up = np.cross(right, forward)
        up = tuple(float(v) for v in true_up * math.cos(roll) + right * math.sin(roll))
    return CameraSpec(
        focal_length_mm=uniform_in(rng, camera_cfg["focal_length_mm"]),
        sensor_width_mm=float(camera_cfg["sensor_width_mm"]),
        sensor_height_mm=float(camera_cfg["sensor_height_mm"]),
        f_number=uniform_in(rng, camera_cfg["f_number"], log=True),
        focus_distance_m=10.0,  # set once the objects are known
        exposure_time_s=uniform_in(rng, camera_cfg["exposure_time_s"], log=True),
        position_m=tuple(float(v) for v in position),
        look_at_m=tuple(float(v) for v in position + 10.0 * forward),
        up=up, mode=mode,
    )


# --------------------------------------------------------------------------- objects
def _headlights(rng: np.random.Generator, lighting_cfg: Mapping, car: SceneObject
                ) -> list[SpotLight]:
    """The two headlights of a car with its lights on (4 degrees below the horizon)."""
    candela = uniform_in(rng, lighting_cfg["headlight_intensity_cd"], log=True)
    intensity = tuple(float(v) for v in radiance_from_luminance(candela, (1.0, 0.97, 0.92)))
    heading_rad = math.radians(car.pose.yaw_deg)
    x, _, z = car.pose.position_m
    length_m, width_m = car.params["length_m"], car.params["width_m"]
    forward = np.array([math.sin(heading_rad), 0.0, math.cos(heading_rad)])
    right = np.array([math.cos(heading_rad), 0.0, -math.sin(heading_rad)])
    beam = forward * math.cos(math.radians(4.0)) \
        + np.array([0.0, -math.sin(math.radians(4.0)), 0.0])
    lights = []
    for side in (-1.0, 1.0):
        position = np.array([x, 0.0, z]) + forward * (length_m / 2 + 0.05) \
            + right * side * (width_m / 2 - 0.3)
        position[1] = 0.62 + car.params["clearance_m"] * 0.5
        lights.append(SpotLight(tuple(float(v) for v in position), tuple(float(v) for v in beam),
                                intensity, float(candela), 35.0, 20.0, car.id))
    return lights


def _add_cars(build: SceneBuilder, car_cfg: Mapping, lighting_cfg: Mapping, night: bool,
              car_lights: tuple) -> None:
    """Moving cars in a lane, parked cars at the curb; lights on at night (moving cars
    always, parked ones by ``parked_lights_on_fraction``)."""
    rng, street = build.rng, build.street
    for _ in range(count_in(rng, car_cfg["count"])):
        model = build.pick_model("car")
        if model is None:
            params = sample_car_shape(rng, choose_weighted(rng, car_cfg["styles"]))
        else:
            params = model_params(model, clearance_m=0.15)
        moving = rng.uniform() < car_cfg["moving_fraction"]
        length_m, width_m = params["length_m"], params["width_m"]
        lane, sample_xz = _lane_or_curb(build, moving, width_m)
        heading_sign = street.lane_heading_sign(lane)

        def sample_yaw(heading_sign=heading_sign):
            return (0.0 if heading_sign > 0 else 180.0) + float(rng.normal(0.0, 1.5))

        spot = build.placer.place(sample_xz, length_m / 2 + 0.4, width_m / 2 + 0.2, sample_yaw,
                                  params["height_m"], lambda x: 0.0, car_cfg["distance_m"])
        if spot is None:
            continue
        x, y, z, yaw = spot
        lights_on = night and (moving or rng.uniform() < lighting_cfg["parked_lights_on_fraction"])
        params["lights_on"] = bool(lights_on)
        speed_m_s = uniform_in(rng, car_cfg["speed_m_s"]) if moving else 0.0
        lights = car_lights if lights_on else None
        if model is None:
            car = SceneObject(build.new_id(), "car", "car", Pose((x, y, z), yaw),
                              velocity_m_s(speed_m_s, yaw), params, car_materials(rng, lights))
        else:
            car = build.library_object(model, "car", spot, velocity_m_s(speed_m_s, yaw), lights,
                                       clearance_m=0.15, lights_on=bool(lights_on))
        build.objects.append(car)
        if lights_on:
            build.spots.extend(_headlights(rng, lighting_cfg, car))


def _lane_or_curb(build: SceneBuilder, moving: bool, width_m: float):
    """``(lane, sample_xz)`` of a vehicle: the centre of a random lane when it moves, else
    parked at the curb of a random side (``sample_xz()`` draws each try's spot)."""
    rng, street = build.rng, build.street
    if moving:
        lane = int(rng.integers(street.lanes))

        def sample_xz():
            return street.lane_centre_x(lane) + float(rng.normal(0.0, 0.15)), build.random_z()
    else:
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        lane = 0 if side < 0 else street.lanes - 1

        def sample_xz():
            gap_m = rng.uniform(0.15, 0.45)
            return side * (build.half_road_m - width_m / 2 - gap_m), build.random_z()
    return lane, sample_xz


def _add_library_vehicles(build: SceneBuilder, count: int, car_cfg: Mapping) -> None:
    """Library trucks, buses and motorbikes (distractors): moving in a lane or parked at
    the curb, as the cars are (their speeds, their distances)."""
    rng, street = build.rng, build.street
    models = build.library.models("vehicle") if build.library is not None else ()
    for _ in range(count if models else 0):
        model = models[int(rng.integers(len(models)))]
        moving = rng.uniform() < car_cfg["moving_fraction"]
        lane, sample_xz = _lane_or_curb(build, moving, model.width_m)
        heading_deg = 0.0 if street.lane_heading_sign(lane) > 0 else 180.0
        spot = build.placer.place(sample_xz, model.length_m / 2 + 0.4, model.width_m / 2 + 0.2,
                                  lambda heading_deg=heading_deg:
                                  heading_deg + float(rng.normal(0.0, 1.5)),
                                  model.height_m, lambda x: 0.0, car_cfg["distance_m"])
        if spot is None:
            continue
        speed_m_s = uniform_in(rng, car_cfg["speed_m_s"]) if moving else 0.0
        build.objects.append(build.library_object(model, None, spot,
                                                  velocity_m_s(speed_m_s, spot[3])))


def _add_bicycles(build: SceneBuilder, bicycle_cfg: Mapping, person_cfg: Mapping) -> None:
    """Ridden bicycles near the curb (each with a rider, the next id) and parked ones on
    the sidewalks; placed before pedestrians so that the lanes stay free for them."""
    rng, street = build.rng, build.street
    for _ in range(count_in(rng, bicycle_cfg["count"])):
        params = sample_bicycle_shape(rng)
        ridden = rng.uniform() < bicycle_cfg["ridden_fraction"]
        model = None if ridden else build.pick_model("bicycle")  # riders ride procedural ones
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        if ridden:
            heading_sign = street.lane_heading_sign(0 if side < 0 else street.lanes - 1)

            def sample_xz(side=side):
                return side * (build.half_road_m - rng.uniform(0.5, 1.1)), build.random_z()

            def sample_yaw(heading_sign=heading_sign):
                return (0.0 if heading_sign > 0 else 180.0) + float(rng.normal(0.0, 4.0))
        else:
            def sample_xz(side=side):
                return build.sidewalk_x(side, 0.4, 0.4, 0.45), build.random_z()

            def sample_yaw():
                return float(rng.choice([0.0, 180.0, 90.0, -90.0])) + float(rng.normal(0.0, 10.0))
        half_len_m, half_wid_m = params["wheelbase_m"] / 2 + 0.45, 0.35
        if model is not None:
            half_len_m, half_wid_m = model.length_m / 2 + 0.1, model.width_m / 2 + 0.1
        spot = build.placer.place(sample_xz, half_len_m, half_wid_m, sample_yaw,
                                  1.1 if not ridden else 1.6, build.ground_y,
                                  bicycle_cfg["distance_m"])
        if spot is None:
            continue
        if model is not None:
            build.objects.append(build.library_object(model, "bicycle", spot))
            continue
        x, y, z, yaw = spot
        speed_m_s = uniform_in(rng, bicycle_cfg["speed_m_s"]) if ridden else 0.0
        velocity = velocity_m_s(speed_m_s, yaw)
        bicycle_id = build.new_id()
        build.objects.append(SceneObject(bicycle_id, "bicycle", "bicycle", Pose((x, y, z), yaw),
                                         velocity, params, bicycle_materials(rng)))
        if ridden:
            rider = sample_person_shape(rng, uniform_in(rng, person_cfg["height_m"]), "riding")
            rider["bicycle"] = {k: params[k] for k in (
                "wheel_radius_m", "wheelbase_m", "seat_height_m", "bar_height_m",
                "bar_width_m", "crank_phase", "frame")}
            build.objects.append(SceneObject(build.new_id(), "person", "person",
                                             Pose((x, y, z), yaw), velocity, rider,
                                             person_materials(rng), rides=bicycle_id))


def road_y(x: float) -> float:
    """The road's height (0) at any ``x`` (crosswalks, also those over the cross street)."""
    return 0.0


def _add_pedestrians(build: SceneBuilder, person_cfg: Mapping) -> None:
    """People on the sidewalks (mostly walking along the street) or crossing the road
    (with street context: on a crosswalk, or on a sidewalk when there is none)."""
    rng = build.rng
    for _ in range(count_in(rng, person_cfg["count"])):
        model = build.pick_model("person")  # library persons stand, at their own height
        height_m = uniform_in(rng, person_cfg["height_m"]) if model is None else model.height_m
        walking = rng.uniform() < person_cfg["walking_fraction"] and model is None
        crossing = rng.uniform() < person_cfg["crossing_fraction"]
        params = sample_person_shape(rng, height_m, "walking" if walking else "standing") \
            if model is None else None
        on_crosswalk = crossing_sampler(build) if crossing and build.street.layout else None
        if on_crosswalk is not None:  # street context: crossings on the crosswalks only
            sample_xz, sample_yaw = on_crosswalk
        elif crossing and not build.street.layout:
            def sample_xz():
                return (float(rng.uniform(-build.half_road_m + 0.5, build.half_road_m - 0.5)),
                        build.random_z())

            def sample_yaw():
                return float(rng.choice([90.0, -90.0])) + float(rng.normal(0.0, 12.0))
        else:
            def sample_xz():
                side = 1.0 if rng.uniform() < 0.5 else -1.0
                return build.sidewalk_x(side, 0.35, 0.35, 0.4), build.random_z()

            def sample_yaw():
                if rng.uniform() < 0.7:
                    return float(rng.choice([0.0, 180.0])) + float(rng.normal(0.0, 10.0))
                return float(rng.uniform(-180.0, 180.0))
        half_m = 0.35 if model is None else max(0.3, model.width_m / 2, model.length_m / 2)
        ground_y = build.ground_y if on_crosswalk is None else road_y  # crosswalks: road
        spot = build.placer.place(sample_xz, half_m, half_m, sample_yaw, height_m, ground_y,
                                  person_cfg["distance_m"])
        if spot is None:
            continue
        if model is not None:
            build.objects.append(build.library_object(model, "person", spot))
            continue
        x, y, z, yaw = spot
        speed_m_s = uniform_in(rng, person_cfg["speed_m_s"]) if walking else 0.0
        build.objects.append(SceneObject(build.new_id(), "person", "person", Pose((x, y, z), yaw),
                                         velocity_m_s(speed_m_s, yaw), params,
                                         person_materials(rng)))


def _focus_distance_m(build: SceneBuilder, camera_cfg: Mapping) -> float:
    """On a target (the nearest, or a random one), else a sampled distance (>= 0.3 m)."""
    rng = build.rng
    targets = [o for o in build.objects if o.cls is not None]
    forward = build.camera.frame()[0]
    if targets and rng.uniform() < camera_cfg["focus_on_object_fraction"]:
        depths = []
        for target in targets:
            height_m = target.params.get("height_m", 1.2)
            centre = np.asarray(target.pose.position_m) + np.array([0.0, 0.5 * height_m, 0.0])
            depths.append(float((centre - build.camera_position) @ forward))
        depths = [d for d in depths if d > 0.5]
        if depths:
            focus_m = min(depths) if rng.uniform() < 0.6 else float(rng.choice(depths))
        else:
            focus_m = uniform_in(rng, camera_cfg["focus_distance_m"], log=True)
    else:
        focus_m = uniform_in(rng, camera_cfg["focus_distance_m"], log=True)
    return float(max(focus_m, 0.3))


# --------------------------------------------------------------------------- the scene
def _lamps_on(sun_and_sky: Mapping, lighting_cfg: Mapping) -> bool:
    """Street lamps (and car lights) are on at night or below ``lamps_on_below_lux``."""
    horizontal_sun = max(math.sin(math.radians(sun_and_sky["sun_elevation_deg"])), 0.0)
    return sun_and_sky["kind"] == "night" or (
        sun_and_sky["sky_illuminance_lux"]
        + skymod.illuminance_lux(sun_and_sky["sun_irradiance"]) * horizontal_sun
        < lighting_cfg["lamps_on_below_lux"])


def sample_scene(config: Mapping, rng: np.random.Generator, *, seed: int | None = None,
                 library: ModelSource | None = None) -> Scene:
    """Sample one street scene from a validated config (see
    :func:`synth.scene.config.load_scene_config`).

    Every random choice comes from ``rng`` in a fixed order. ``seed`` is only recorded
    (``Scene.seed``; the CLI passes the seed it made ``rng`` from); when None an integer
    is drawn from ``rng`` so every scene carries a render seed. ``library``: the asset
    library's models (:func:`synth.library.scenes.scene_library`), needed when the config
    asks for library objects (its ``assets`` section; :mod:`synth.scene.mix`), else
    :class:`InputError` (a scene never silently falls back to other objects).
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator")
    wants_library = library_requested(config)
    if wants_library and library is None:
        raise InputError("the scene config asks for library objects (assets.library_share, "
                         "assets.vehicles) but no asset library was given; "
                         "see synth.library.scenes.scene_library")
    if seed is None:
        seed = int(rng.integers(0, 2**31 - 1))
    objects_cfg, street_cfg, lighting_cfg, camera_cfg = (
        config[k] for k in ("objects", "street", "lighting", "camera"))
    street = _sample_street(rng, street_cfg)
    sun_and_sky = _sample_sun_and_sky(rng, lighting_cfg)
    camera = _sample_camera(rng, camera_cfg, street)
    context_cfg = config.get("context")  # street context: only when the section is there
    if context_cfg is not None:
        street = sample_layout(rng, context_cfg, street, camera)
    placer = Placer(camera, int(objects_cfg["placement_tries"]),
                    float(objects_cfg["in_view_margin"]), float(objects_cfg["max_frame_fraction"]))
    if context_cfg is not None:
        placer.surface = functools.partial(surface_y, street)
    build = SceneBuilder(rng, street, camera, placer, library if wants_library else None,
                          dict(config["assets"]["library_share"]) if wants_library else {})
    lamps_on = _lamps_on(sun_and_sky, lighting_cfg)
    night = sun_and_sky["kind"] == "night" or lamps_on
    # Luminance of car lamps and lit windows: one value per scene (cd/m^2), so that the
    # renderer merges all of them into few emitters.
    car_lights = (
        tuple(float(v) for v in radiance_from_luminance(float(rng.uniform(3e4, 8e4)),
                                                        (1.0, 0.97, 0.92))),
        tuple(float(v) for v in radiance_from_luminance(float(rng.uniform(300.0, 1500.0)),
                                                        (1.0, 0.08, 0.05))),
    )
    window_emission = tuple(float(v) for v in radiance_from_luminance(
        float(rng.uniform(5.0, 40.0)), (1.0, 0.85, 0.6)))

    if context_cfg is not None:
        add_context(build, context_cfg, objects_cfg["car"])
    _add_cars(build, objects_cfg["car"], lighting_cfg, night, car_lights)
    if wants_library:
        _add_library_vehicles(build, count_in(rng, config["assets"]["vehicles"]),
                              objects_cfg["car"])
    _add_bicycles(build, objects_cfg["bicycle"], objects_cfg["person"])
    _add_pedestrians(build, objects_cfg["person"])
    lamp_lux = add_street_lamps(build, lighting_cfg, lamps_on)
    add_sidewalk_distractors(build, objects_cfg["distractors"])
    add_buildings(build, street_cfg, objects_cfg["distractors"]["buildings_per_side"], night,
                   window_emission)
    camera = dataclasses.replace(camera, focus_distance_m=_focus_distance_m(build, camera_cfg))
    textures = None  # drawn last: a textured scene is its flat scene plus its tiles' seed
    if config.get("textures", {}).get("enabled"):
        textures = {"atlas_size": int(config["textures"]["atlas_size"]),
                    "seed": int(rng.integers(0, 2**31 - 1))}

    objects, spots = tuple(build.objects), tuple(build.spots)
    clouds = None  # then the sky's clouds and the street's slope (context subsections)
    if context_cfg is not None and "clouds" in context_cfg:
        clouds = sample_clouds(rng, context_cfg["clouds"])
    if context_cfg is not None and "slope" in context_cfg:
        grade = sample_grade(rng, context_cfg["slope"])
        if grade is not None:
            objects, spots, camera, street = apply_slope(objects, spots, camera, street, grade)
    lighting = Lighting(lamps_on=bool(lamps_on), lamp_illuminance_lux=lamp_lux,
                        spots=spots, clouds=clouds, **sun_and_sky)
    return Scene(objects=objects, street=street, lighting=lighting, camera=camera,
                 seed=int(seed), textures=textures)
