"""Distractors of a sampled street scene (no class, no label): street lamps, sign poles,
boxes or library street props, vegetation or library trees and hedges, and buildings.
Each function draws from the builder's generator in a fixed order
(:func:`synth.scene.sampler.sample_scene` calls them in a fixed order too).
"""

from __future__ import annotations

from collections.abc import Mapping

from ..units import radiance_from_luminance
from .builder import SceneBuilder
from .context import crosses_cross_street, in_cross_street
from .data import Material, Pose, SceneObject
from .mix import LibraryModel, footprint_half_m, prop_yaw_deg
from .objects import count_in, hsv_color, jitter_color, srgb_to_linear, uniform_in

#: Street lamps are placed only within this distance along the street from the camera (m).
LAMP_RANGE_M = 150.0


def add_street_lamps(build: SceneBuilder, lighting_cfg: Mapping, lamps_on: bool
                      ) -> float | None:
    """A row of street lamps on each curb (distractors; emitting when ``lamps_on``).
    Returns the illuminance below a lamp (lux) when they are on, else None."""
    rng = build.rng
    spacing_m = uniform_in(rng, lighting_cfg["lamp_spacing_m"])
    lamp_height_m = uniform_in(rng, lighting_cfg["lamp_height_m"])
    lamp_cd = uniform_in(rng, lighting_cfg["lamp_intensity_cd"], log=True)
    lamp_colour = (1.0, 0.93, 0.82) if rng.uniform() < 0.6 else (1.0, 0.68, 0.32)  # LED / sodium
    head_area_m2 = 0.55 * 0.22
    lamp_emission = tuple(float(v) for v in radiance_from_luminance(lamp_cd / head_area_m2,
                                                                    lamp_colour))
    for side in (-1.0, 1.0):
        first_z_m = float(rng.uniform(0.0, spacing_m))
        arm_m = float(rng.uniform(1.0, 2.2))
        for k in range(int((build.z_max_m - build.z_min_m) / spacing_m) + 1):
            z = build.z_min_m + first_z_m + k * spacing_m
            if z > build.z_max_m or abs(z - build.camera_position[2]) > LAMP_RANGE_M:
                continue
            x = side * (build.half_road_m + 0.45)
            if in_cross_street(build.street, z, 1.0) or not build.placer.reserve(x, z, 0.3, 0.3,
                                                                                 0.0):
                continue
            lens = Material("lamp", (0.8, 0.8, 0.75), lamp_emission) if lamps_on \
                else Material("plastic", (0.7, 0.7, 0.68))
            build.objects.append(SceneObject(
                build.new_id(), None, "street_lamp",
                Pose((x, build.curb_m, z), 90.0 if side < 0 else -90.0),
                params={"height_m": lamp_height_m, "arm_m": arm_m, "radius_m": 0.07,
                        "head_size_m": [0.55, 0.12, 0.22]},
                materials={"pole": Material("metal", (0.32, 0.33, 0.34)),
                           "head": Material("plastic", (0.25, 0.25, 0.26)),
                           "lens": lens}))
    return lamp_cd / lamp_height_m ** 2 if lamps_on else None


def _add_poles(build: SceneBuilder, count: int, sample_xz) -> None:
    rng = build.rng
    for _ in range(count):
        params = {"height_m": float(rng.uniform(2.2, 4.0)),
                  "radius_m": float(rng.uniform(0.03, 0.08)),
                  "sign": bool(rng.uniform() < 0.6),
                  "sign_size_m": [float(rng.uniform(0.4, 0.8)), float(rng.uniform(0.4, 0.8))]}
        spot = build.placer.place(sample_xz, 0.25, 0.25, lambda: float(rng.uniform(-180, 180)),
                                  params["height_m"], build.ground_y, [1.0, 120.0])
        if spot is None:
            continue
        x, y, z, yaw = spot
        pole = Material("metal", jitter_color(rng, (0.35, 0.36, 0.37), 0.2))
        sign = Material("plastic", hsv_color(rng.uniform(), rng.uniform(0.3, 1.0),
                                             rng.uniform(0.4, 0.95)))
        build.objects.append(SceneObject(build.new_id(), None, "pole", Pose((x, y, z), yaw),
                                         params=params, materials={"pole": pole, "sign": sign}))


def _add_library_prop(build: SceneBuilder, model: LibraryModel, sample_xz) -> None:
    """A library street prop (bench, bin, hydrant, railing, ...) on a sidewalk."""
    rng, last_x = build.rng, [0.0]

    def sample_xz_noting_side():
        last_x[0], z = sample_xz()
        return last_x[0], z

    half_len_m, half_wid_m = footprint_half_m(model)
    spot = build.placer.place(sample_xz_noting_side, half_len_m + 0.1, half_wid_m + 0.1,
                              lambda: prop_yaw_deg(rng, model, 1.0 if last_x[0] > 0 else -1.0),
                              model.height_m, build.ground_y, [1.0, 100.0])
    if spot is not None:
        build.objects.append(build.library_object(model, None, spot))


def _add_boxes(build: SceneBuilder, count: int, sample_xz) -> None:
    rng = build.rng
    for _ in range(count):
        model = build.pick_model("prop")
        if model is not None:
            _add_library_prop(build, model, sample_xz)
            continue
        shape = "cylinder" if rng.uniform() < 0.4 else "box"
        size_m = [float(rng.uniform(0.4, 1.2)), float(rng.uniform(0.5, 1.4)),
                  float(rng.uniform(0.4, 1.2))]
        spot = build.placer.place(sample_xz, size_m[2] / 2 + 0.1, size_m[0] / 2 + 0.1,
                                  lambda: float(rng.uniform(-180, 180)), size_m[1],
                                  build.ground_y, [1.0, 100.0])
        if spot is None:
            continue
        x, y, z, yaw = spot
        colour = hsv_color(rng.uniform(), rng.uniform(0.0, 0.8), rng.uniform(0.15, 0.8))
        surface = Material("plastic" if rng.uniform() < 0.5 else "matte", colour)
        build.objects.append(SceneObject(build.new_id(), None, "box", Pose((x, y, z), yaw),
                                         params={"size_m": size_m, "shape": shape},
                                         materials={"surface": surface}))


def _add_vegetation(build: SceneBuilder, count: int, sample_xz) -> None:
    rng = build.rng
    for _ in range(count):
        model = build.pick_model("vegetation")
        if model is not None:
            half_m = max(footprint_half_m(model))
            spot = build.placer.place(sample_xz, half_m, half_m,
                                      lambda: float(rng.uniform(-180, 180)), model.height_m,
                                      build.ground_y, [2.0, 120.0])
            if spot is not None:
                build.objects.append(build.library_object(model, None, spot))
            continue
        tree = rng.uniform() < 0.5
        radius_m = float(rng.uniform(1.2, 2.8) if tree else rng.uniform(0.4, 1.1))
        params = {"tree": bool(tree), "radius_m": radius_m,
                  "trunk_height_m": float(rng.uniform(1.8, 3.5)) if tree else 0.0,
                  "squash": float(rng.uniform(0.6, 1.0)),
                  "bumps": [[float(v) for v in rng.normal(0.0, 1.0, 3)]
                            + [float(rng.uniform(0.05, 0.25))] for _ in range(8)]}
        half_size_m = 0.3 if tree else radius_m
        spot = build.placer.place(sample_xz, half_size_m, half_size_m,
                                  lambda: float(rng.uniform(-180, 180)), 2 * radius_m,
                                  build.ground_y, [2.0, 120.0])
        if spot is None:
            continue
        x, y, z, yaw = spot
        leaves = Material("matte", jitter_color(rng, (0.045, 0.09, 0.025), 0.25))
        trunk = Material("matte", jitter_color(rng, (0.08, 0.05, 0.03), 0.2))
        build.objects.append(SceneObject(build.new_id(), None, "vegetation",
                                         Pose((x, y, z), yaw), params=params,
                                         materials={"leaves": leaves, "trunk": trunk}))


def add_sidewalk_distractors(build: SceneBuilder, distractor_cfg: Mapping) -> None:
    """Poles with signs, boxes / bins and trees / bushes on the sidewalks."""
    rng = build.rng

    def sample_xz():
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        return build.sidewalk_x(side, 0.3, 0.2, 0.35), build.random_z()

    _add_poles(build, count_in(rng, distractor_cfg["poles"]), sample_xz)
    _add_boxes(build, count_in(rng, distractor_cfg["boxes"]), sample_xz)
    _add_vegetation(build, count_in(rng, distractor_cfg["vegetation"]), sample_xz)


def add_buildings(build: SceneBuilder, street_cfg: Mapping, per_side: list, night: bool,
                   window_emission: tuple) -> None:
    """A row of blocks behind each sidewalk, from behind the camera along the street;
    windows lit at night."""
    rng = build.rng
    for side in (-1.0, 1.0):
        count = count_in(rng, per_side)
        next_z_m = build.camera_position[2] - float(rng.uniform(10.0, 40.0))
        for _ in range(count):
            width_m = float(rng.uniform(8.0, 25.0))
            depth_m = float(rng.uniform(8.0, 16.0))
            height_m = uniform_in(rng, street_cfg["building_height_m"])
            setback_m = uniform_in(rng, street_cfg["building_setback_m"])
            x = side * (build.half_road_m + build.street.sidewalk_width_m + setback_m
                        + depth_m / 2)
            centre_z_m = next_z_m + width_m / 2
            next_z_m += width_m + float(rng.uniform(0.0, 6.0))
            if centre_z_m - width_m / 2 > build.z_max_m:
                break
            facade = hsv_color(rng.uniform(0.0, 0.15), rng.uniform(0.05, 0.45),
                               rng.uniform(0.35, 0.85)) if rng.uniform() < 0.7 \
                else jitter_color(rng, srgb_to_linear((0.55, 0.55, 0.55)), 0.2)
            lit = bool(night)
            if crosses_cross_street(build.street, centre_z_m - width_m / 2,
                                    centre_z_m + width_m / 2):
                continue
            build.objects.append(SceneObject(
                build.new_id(), None, "building",
                Pose((x, build.curb_m, centre_z_m), 90.0 if side < 0 else -90.0),
                params={"width_m": width_m, "depth_m": depth_m, "height_m": height_m,
                        "floor_height_m": float(rng.uniform(2.8, 3.6)),
                        "window_frac": [float(rng.uniform(0.35, 0.65)),
                                        float(rng.uniform(0.4, 0.65))],
                        "bay_m": float(rng.uniform(2.0, 3.5)),
                        "lit_fraction": float(rng.uniform(0.1, 0.5)) if lit else 0.0,
                        "lit_pattern": int(rng.integers(0, 2**31 - 1))},
                materials={"facade": Material("matte", facade),
                           "window": Material("window",
                                              jitter_color(rng, (0.02, 0.025, 0.03), 0.2)),
                           "window_lit": Material("lamp", (0.7, 0.6, 0.45), window_emission)
                           if lit else Material("window", (0.02, 0.025, 0.03)),
                           "roof": Material("matte", jitter_color(rng, (0.15, 0.15, 0.15), 0.2))}))
