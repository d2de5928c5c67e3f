"""Street context of a sampled scene (the optional ``context`` config section): the layout
(a cross street with crosswalks on every side, the mid-block crosswalk, parking bays) and
street furniture (traffic lights, signs on poles, bollard rows, fences and railings, bike
racks with bicycles parked at them, rows of parked cars, street trees).

Everything is drawn from the scene's ONE generator in a fixed order, and only when the
config has a ``context`` section: a config without it (``datasets/bench.yaml``,
``scenes/street.yaml``) draws exactly what it drew before. Furniture has no class (it is
never labelled) but has its own instance id, so it occludes labelled objects in the
render like any other object; the parked cars and the bicycles at racks are labelled
objects (``car``, ``bicycle``).

Ground surfaces (world metres, ``x`` across the street, ``z`` along it): the road
``|x| < road_width / 2`` at ``y = 0`` and the cross street's road; the sidewalks at the
curb's height, cut where the cross street passes; crosswalks lie on the road.
:func:`surface_y` says where an object may stand; :func:`sidewalk_rects` and
:func:`crosswalk_rects` are the polygons (rectangles) the tests check ground contacts
against.

>>> import numpy as np
>>> from synth.scene import make_street
>>> s = make_street(layout={"cross_street": {"z_m": 30.0, "width_m": 8.0,
...     "sidewalk_width_m": 3.0, "half_length_m": 150.0}, "crosswalks": []})
>>> in_cross_street(s, 31.0), in_cross_street(s, 20.0), surface_y(s, 5.0, 31.0, 0.13)
(True, False, None)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from .builder import SceneBuilder
from .data import CameraSpec, Material, Pose, SceneObject, Street
from .mix import model_params
from .objects import (
    bicycle_materials,
    car_materials,
    choose_weighted,
    count_in,
    hsv_color,
    jitter_color,
    sample_bicycle_shape,
    sample_car_shape,
    uniform_in,
)

#: How far the cross street runs to each side of the street's axis (m).
CROSS_STREET_HALF_LENGTH_M = 150.0
#: Street trees and traffic lights are placed within this distance along the street (m).
CONTEXT_RANGE_M = 120.0
#: Width of a parking bay from the curb (m).
PARKING_BAY_WIDTH_M = 2.3


# --------------------------------------------------------------------------- layout
def sample_layout(rng: np.random.Generator, context_cfg: Mapping, street: Street,
                  camera: CameraSpec) -> Street:
    """``street`` with a layout: with probability ``intersection_probability`` a cross
    street ahead of the camera (and its four crosswalks), plus the street's mid-block
    crosswalk as a crosswalk polygon."""
    hw, sw = street.road_width_m / 2, street.sidewalk_width_m
    layout: dict = {"crosswalks": [], "parking_rows": []}
    midblock_z = street.crosswalk_z_m
    if midblock_z is not None:
        layout["crosswalks"].append([-hw, hw, midblock_z - 1.5, midblock_z + 1.5, "x"])
    if rng.uniform() < context_cfg["intersection_probability"]:
        width_m = uniform_in(rng, context_cfg["cross_street_width_m"])
        ahead = 1.0 if camera.frame()[0][2] >= 0 else -1.0
        zc = ahead * uniform_in(rng, context_cfg["cross_street_distance_m"])
        cross_sidewalk_m = float(rng.uniform(2.0, 4.0))
        clear_m = width_m / 2 + cross_sidewalk_m + 6.0
        if midblock_z is not None and abs(zc - midblock_z) < clear_m:
            zc = midblock_z + math.copysign(clear_m, zc - midblock_z)
        lo = street.z_start_m + clear_m + 5.0
        zc = float(np.clip(zc, lo, street.z_start_m + street.length_m - clear_m - 5.0))
        layout["cross_street"] = {"z_m": zc, "width_m": width_m,
                                  "sidewalk_width_m": cross_sidewalk_m,
                                  "half_length_m": CROSS_STREET_HALF_LENGTH_M}
        for sign in (-1.0, 1.0):
            z_in = zc + sign * (width_m / 2 + 0.5)
            z_out = zc + sign * (width_m / 2 + 3.5)
            layout["crosswalks"].append([-hw, hw, min(z_in, z_out), max(z_in, z_out), "x"])
            xa, xb = sorted((sign * (hw + 0.4), sign * (hw + min(sw, 3.4))))
            layout["crosswalks"].append([xa, xb, zc - width_m / 2 + 0.3,
                                         zc + width_m / 2 - 0.3, "z"])
    return dataclasses.replace(street, layout=layout)


def in_cross_street(street: Street, z: float, margin_m: float = 0.0) -> bool:
    """Whether ``z`` is within ``margin_m`` of the cross street's road (False without one)."""
    cross = street.layout.get("cross_street") if street.layout else None
    if cross is None:
        return False
    return abs(z - cross["z_m"]) < cross["width_m"] / 2 + margin_m


def crosses_cross_street(street: Street, z0: float, z1: float) -> bool:
    """Whether ``[z0, z1]`` meets the cross street or its sidewalks (a building there
    would stand on them; False without a cross street)."""
    cross = street.layout.get("cross_street") if street.layout else None
    if cross is None:
        return False
    reach = cross["width_m"] / 2 + cross["sidewalk_width_m"]
    return z1 > cross["z_m"] - reach and z0 < cross["z_m"] + reach


def surface_y(street: Street, x: float, z: float, asked_y: float,
              reach_m: float = 0.5) -> float | None:
    """The ground height for an object at ``(x, z)`` that asked for ``asked_y`` (the
    curb's: a sidewalk object; 0: a road object), or None where it may not stand: a
    sidewalk object whose footprint (``reach_m`` from its centre, plus 0.2 m) meets the
    cross street's road."""
    on_sidewalk_side = abs(x) > street.road_width_m / 2
    if asked_y > 0.0 and on_sidewalk_side and in_cross_street(street, z, reach_m + 0.2):
        return None
    return asked_y


def crosswalk_rects(street: Street) -> list[tuple[float, float, float, float]]:
    """The crosswalks as ``(x0, x1, z0, z1)`` (on the road, ``y = 0``)."""
    return [tuple(map(float, c[:4])) for c in street.layout.get("crosswalks", [])]


def sidewalk_rects(street: Street) -> list[tuple[float, float, float, float]]:
    """The sidewalks as ``(x0, x1, z0, z1)`` (at the curb's height): the street's two,
    cut by the cross street, and the cross street's four."""
    hw, sw = street.road_width_m / 2, street.sidewalk_width_m
    z0, z1 = street.z_start_m, street.z_start_m + street.length_m
    cross = street.layout.get("cross_street") if street.layout else None
    spans = [(z0, z1)]
    if cross is not None:
        zc, w = cross["z_m"], cross["width_m"]
        spans = [(z0, zc - w / 2), (zc + w / 2, z1)]
    rects = [(min(s * hw, s * (hw + sw)), max(s * hw, s * (hw + sw)), a, b)
             for s in (-1.0, 1.0) for a, b in spans]
    if cross is not None:
        zc, w, cw = cross["z_m"], cross["width_m"], cross["sidewalk_width_m"]
        far = cross["half_length_m"]
        for s in (-1.0, 1.0):
            for t in (-1.0, 1.0):
                za, zb = sorted((zc + t * w / 2, zc + t * (w / 2 + cw)))
                xa, xb = sorted((s * (hw + sw), s * far))
                rects.append((xa, xb, za, zb))
    return rects


def crossing_sampler(build: SceneBuilder):
    """``(sample_xz, sample_yaw)`` of a person on a random crosswalk of the layout (each
    try picks a crosswalk), or None when the street has none."""
    rng, crossings = build.rng, build.street.layout.get("crosswalks", [])
    if not crossings:
        return None
    axis_of = [c[4] for c in crossings]
    picked = [0]

    def sample_xz():
        k = int(rng.integers(len(crossings)))
        picked[0] = k
        x0, x1, z0, z1 = crossings[k][:4]
        return float(rng.uniform(x0 + 0.3, x1 - 0.3)), float(rng.uniform(z0 + 0.3, z1 - 0.3))

    def sample_yaw():
        base = [90.0, -90.0] if axis_of[picked[0]] == "x" else [0.0, 180.0]
        return float(rng.choice(base)) + float(rng.normal(0.0, 8.0))

    return sample_xz, sample_yaw


# --------------------------------------------------------------------------- furniture
def _furniture(build: SceneBuilder, position, yaw_deg: float, params: dict,
               materials: dict) -> None:
    build.objects.append(SceneObject(build.new_id(), None, "furniture",
                                     Pose(tuple(float(v) for v in position), float(yaw_deg)),
                                     params=params, materials=materials))


def _traffic_light_materials(rng: np.random.Generator) -> dict:
    lit = int(rng.integers(3))
    dim = ((0.12, 0.02, 0.02), (0.14, 0.08, 0.01), (0.02, 0.1, 0.05))
    bright = ((0.85, 0.06, 0.04), (0.9, 0.5, 0.03), (0.05, 0.8, 0.35))
    housing = (0.02, 0.02, 0.022) if rng.uniform() < 0.7 else (0.55, 0.45, 0.05)
    return {"pole": Material("metal", jitter_color(rng, (0.3, 0.31, 0.32), 0.15)),
            "housing": Material("plastic", jitter_color(rng, housing, 0.1)),
            **{part: Material("plastic", bright[k] if k == lit else dim[k])
               for k, part in enumerate(("lens_red", "lens_amber", "lens_green"))}}


def add_traffic_lights(build: SceneBuilder) -> None:
    """A traffic light at each corner before the cross street's crosswalks and at both
    ends of the mid-block crosswalk, facing the traffic that drives at it."""
    rng, street = build.rng, build.street
    hw = build.half_road_m
    spots = []
    cross = street.layout.get("cross_street")
    if cross is not None:
        reach = cross["width_m"] / 2 + 4.2
        spots += [(s, cross["z_m"] - reach, 180.0) for s in (-1.0, 1.0)]
        spots += [(s, cross["z_m"] + reach, 0.0) for s in (-1.0, 1.0)]
    if street.crosswalk_z_m is not None:
        spots += [(-1.0, street.crosswalk_z_m - 2.2, 180.0),
                  (1.0, street.crosswalk_z_m + 2.2, 0.0)]
    for side, z, yaw in spots:
        params = {"kind": "traffic_light", "height_m": float(rng.uniform(2.6, 3.3)),
                  "radius_m": 0.06, "housing_size_m": [0.32, 0.95, 0.26]}
        materials = _traffic_light_materials(rng)
        x = side * (hw + 0.45)
        if abs(z - build.camera_position[2]) > CONTEXT_RANGE_M \
                or not build.placer.reserve(x, z, 0.35, 0.35, 0.0):
            continue
        _furniture(build, (x, build.curb_m, z), yaw, params, materials)


def _sidewalk_row_sampler(build: SceneBuilder, side: float, x: float):
    def sample_xz():
        return side * x, build.random_z()
    return sample_xz


def add_sign_poles(build: SceneBuilder, count: int) -> None:
    """Posts with one or two signs (disc, triangle, octagon, diamond, rectangle) near
    the curb, their faces towards the oncoming traffic of their side."""
    rng = build.rng
    for _ in range(count):
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        shapes = [str(rng.choice(["disc", "triangle", "octagon", "diamond", "rect"]))
                  for _ in range(1 if rng.uniform() < 0.7 else 2)]
        params = {"kind": "sign_pole", "height_m": float(rng.uniform(2.4, 3.2)),
                  "radius_m": 0.03, "sign_size_m": float(rng.uniform(0.5, 0.8)),
                  "shapes": shapes}
        face = hsv_color(float(rng.choice([0.0, 0.6, 0.12, 0.33])), rng.uniform(0.6, 0.95),
                         rng.uniform(0.55, 0.9))
        materials = {"pole": Material("metal", jitter_color(rng, (0.4, 0.41, 0.42), 0.1)),
                     "sign": Material("paint", face),
                     "sign_back": Material("metal", (0.45, 0.45, 0.46))}
        yaw = (0.0 if side > 0 else 180.0) + float(rng.normal(0.0, 5.0))
        spot = build.placer.place(_sidewalk_row_sampler(build, side, build.half_road_m + 0.35),
                                  0.25, 0.25, lambda yaw=yaw: yaw, params["height_m"],
                                  build.ground_y, [2.0, 80.0])
        if spot is not None:
            _furniture(build, spot[:3], spot[3], params, materials)


def add_bollard_rows(build: SceneBuilder, count: int) -> None:
    """Rows of 3-8 bollards along the curb."""
    rng = build.rng
    for _ in range(count):
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        params = {"kind": "bollards", "count": int(rng.integers(3, 9)),
                  "spacing_m": float(rng.uniform(1.2, 1.8)),
                  "height_m": float(rng.uniform(0.75, 1.0)),
                  "radius_m": float(rng.uniform(0.06, 0.11))}
        colour = (0.03, 0.03, 0.03) if rng.uniform() < 0.5 else (0.35, 0.36, 0.37)
        materials = {"post": Material("metal" if colour[0] > 0.1 else "paint",
                                      jitter_color(rng, colour, 0.1)),
                     "band": Material("paint", (0.8, 0.8, 0.78) if rng.uniform() < 0.6
                                      else (0.75, 0.08, 0.05))}
        half_len_m = params["count"] * params["spacing_m"] / 2
        spot = build.placer.place(_sidewalk_row_sampler(build, side, build.half_road_m + 0.3),
                                  half_len_m, 0.2, lambda: 0.0, params["height_m"],
                                  build.ground_y, [2.0, 60.0])
        if spot is not None:
            _furniture(build, spot[:3], 0.0, params, materials)


def add_fences(build: SceneBuilder, count: int) -> None:
    """Railings along the curb or the sidewalk's outer edge, 4-20 m long."""
    rng = build.rng
    for _ in range(count):
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        at_curb = rng.uniform() < 0.5
        params = {"kind": "fence", "length_m": float(rng.uniform(4.0, 20.0)),
                  "height_m": float(rng.uniform(0.9, 1.2)),
                  "post_spacing_m": float(rng.uniform(1.5, 2.6)),
                  "balusters": bool(rng.uniform() < 0.5)}
        colour = hsv_color(rng.uniform(), rng.uniform(0.0, 0.6), rng.uniform(0.1, 0.6))
        materials = {"metal": Material("paint" if rng.uniform() < 0.6 else "metal", colour)}
        x = build.half_road_m + (0.25 if at_curb else build.street.sidewalk_width_m - 0.15)
        spot = build.placer.place(_sidewalk_row_sampler(build, side, x), params["length_m"] / 2,
                                  0.12, lambda: 0.0, params["height_m"], build.ground_y,
                                  [2.0, 80.0])
        if spot is not None:
            _furniture(build, spot[:3], 0.0, params, materials)


def _rack_bicycle(build: SceneBuilder, x: float, y: float, z: float, side: float) -> None:
    """A bicycle parked at a rack hoop, across the sidewalk (labelled ``bicycle``)."""
    rng = build.rng
    yaw = (-90.0 if side > 0 else 90.0) if rng.uniform() < 0.5 else (90.0 if side > 0 else -90.0)
    model = build.pick_model("bicycle")
    if model is not None:
        build.objects.append(build.library_object(model, "bicycle", (x, y, z, yaw)))
        return
    build.objects.append(SceneObject(build.new_id(), "bicycle", "bicycle", Pose((x, y, z), yaw),
                                     (0.0, 0.0, 0.0), sample_bicycle_shape(rng),
                                     bicycle_materials(rng)))


#: Bicycles stand this far (m) from the plane of their hoop: clear of the hoop and,
#: with the hoop spacing, of the next one (handlebars are at most 0.32 m to a side).
RACK_BICYCLE_OFFSET_M = 0.4
RACK_HOOP_SPACING_M = 0.95


def add_bike_racks(build: SceneBuilder, count: int, bicycles_per_rack: list) -> None:
    """Racks of 3-6 hoops across the sidewalk, a bicycle at some of the hoops."""
    rng = build.rng
    sidewalk_m = build.street.sidewalk_width_m
    for _ in range(count):
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        hoops = int(rng.integers(3, 7))
        params = {"kind": "bike_rack", "hoops": hoops, "spacing_m": RACK_HOOP_SPACING_M,
                  "width_m": float(rng.uniform(0.6, 0.8)), "height_m": float(rng.uniform(0.75, 0.9)),
                  "tube_radius_m": 0.025}
        materials = {"metal": Material("metal", jitter_color(rng, (0.5, 0.5, 0.52), 0.15))}
        n_bicycles = min(hoops, count_in(rng, bicycles_per_rack))
        if sidewalk_m < 2.2:  # no room for a bicycle across the sidewalk
            continue
        half_len_m = hoops * RACK_HOOP_SPACING_M / 2 + 0.35
        spot = build.placer.place(_sidewalk_row_sampler(build, side, build.half_road_m + 1.1),
                                  half_len_m, 1.0, lambda: 0.0, 1.1, build.ground_y, [3.0, 40.0])
        if spot is None:
            continue
        x, y, z, _ = spot
        _furniture(build, (x, y, z), 0.0, params, materials)
        hoop_z = [(k - (hoops - 1) / 2) * RACK_HOOP_SPACING_M for k in range(hoops)]
        for k in sorted(rng.choice(hoops, size=n_bicycles, replace=False).tolist()):
            _rack_bicycle(build, x, y, z + hoop_z[k] + RACK_BICYCLE_OFFSET_M, side)


def _parking_side(build: SceneBuilder, rng: np.random.Generator) -> float | None:
    """A side whose curb lane is not the camera car's lane (+1 / -1), or None."""
    street = build.street
    sides = []
    for side in (-1.0, 1.0):
        lane = 0 if side < 0 else street.lanes - 1
        in_lane = abs(build.camera_position[0] - street.lane_centre_x(lane)) \
            < street.lane_width_m / 2
        if not (build.camera.mode == "car_mounted" and in_lane):
            sides.append(side)
    side = float(rng.choice([-1.0, 1.0]))
    return side if side in sides else (sides[0] if sides else None)


def add_parked_rows(build: SceneBuilder, rows: int, cars_per_row: list,
                    car_cfg: Mapping) -> None:
    """Rows of parked cars in marked bays along the curb (labelled ``car``; their lights
    off), from a few metres ahead of the camera; 15 % of the bays are empty (and kept
    free of other cars); bays over a crosswalk or the cross street are left out."""
    rng, street = build.rng, build.street
    hw = build.half_road_m
    ahead = 1.0 if build.camera.frame()[0][2] >= 0 else -1.0
    for _ in range(rows):
        side = _parking_side(build, rng)
        n_bays = count_in(rng, cars_per_row)
        bay_m = float(rng.uniform(5.8, 6.4))
        start = float(build.camera_position[2]) + ahead * float(rng.uniform(3.0, 35.0))
        boundaries = [start + ahead * k * bay_m for k in range(n_bays + 1)]
        occupied = [bool(rng.uniform() < 0.85) for _ in range(n_bays)]
        if side is None:
            continue
        heading = 0.0 if street.lane_heading_sign(0 if side < 0 else street.lanes - 1) > 0 \
            else 180.0
        kept = []
        for k in range(n_bays):
            za, zb = sorted(boundaries[k:k + 2])
            if _blocked(street, za - 1.0, zb + 1.0) or za < build.z_min_m or zb > build.z_max_m:
                continue
            if occupied[k]:
                free = _parked_car(build, side, (za + zb) / 2, heading, car_cfg)
            else:  # an empty bay stays empty (no car drives or parks across it)
                free = build.placer.reserve(side * (hw - PARKING_BAY_WIDTH_M / 2),
                                            (za + zb) / 2, (zb - za) / 2,
                                            PARKING_BAY_WIDTH_M / 2 - 0.2, 0.0)
            if free:  # a bay taken by something else (another row) is not marked
                kept.append((za, zb))
        if kept:
            build.street.layout["parking_rows"].append(
                {"side": side, "width_m": PARKING_BAY_WIDTH_M,
                 "boundaries_z_m": sorted({z for pair in kept for z in pair})})


def _blocked(street: Street, z0: float, z1: float) -> bool:
    """Whether ``[z0, z1]`` meets a crosswalk across the street or the cross street."""
    cross = street.layout.get("cross_street")
    if cross is not None and z1 > cross["z_m"] - cross["width_m"] / 2 \
            and z0 < cross["z_m"] + cross["width_m"] / 2:
        return True
    return any(c[4] == "x" and z1 > c[2] and z0 < c[3] for c in street.layout["crosswalks"])


def _parked_car(build: SceneBuilder, side: float, z: float, heading_deg: float,
                car_cfg: Mapping) -> bool:
    """A car parked in the bay centred at ``z`` (True), or none where the bay is not
    free (False)."""
    rng = build.rng
    model = build.pick_model("car")
    params = sample_car_shape(rng, choose_weighted(rng, car_cfg["styles"])) if model is None \
        else model_params(model, clearance_m=0.15, lights_on=False)
    width_m, length_m = params["width_m"], params["length_m"]
    x = side * (build.half_road_m - width_m / 2 - float(rng.uniform(0.2, 0.4)))
    z = z + float(rng.uniform(-0.25, 0.25))
    yaw = heading_deg + float(rng.normal(0.0, 1.0))
    if not build.placer.reserve(x, z, length_m / 2 + 0.2, width_m / 2 + 0.1, yaw):
        return False
    if model is not None:
        build.objects.append(build.library_object(model, "car", (x, 0.0, z, yaw),
                                                  clearance_m=0.15, lights_on=False))
        return True
    build.objects.append(SceneObject(build.new_id(), "car", "car", Pose((x, 0.0, z), yaw),
                                     (0.0, 0.0, 0.0), params, car_materials(rng, None)))
    return True


def add_street_trees(build: SceneBuilder, probability: float, spacing_m: list) -> None:
    """With ``probability`` per side, a row of trees near the curb (trunks high enough
    that vans and persons pass under their crowns)."""
    rng, street = build.rng, build.street
    for side in (-1.0, 1.0):
        planted = rng.uniform() < probability
        spacing = uniform_in(rng, spacing_m)
        first = float(rng.uniform(0.0, spacing))
        if not planted or street.sidewalk_width_m < 1.6:
            continue
        x = side * (build.half_road_m + min(1.0, street.sidewalk_width_m / 2))
        z = build.camera_position[2] - CONTEXT_RANGE_M + first
        while z < build.camera_position[2] + CONTEXT_RANGE_M:
            params = {"tree": True, "radius_m": float(rng.uniform(1.2, 2.0)),
                      "trunk_height_m": float(rng.uniform(3.2, 4.0)),
                      "squash": float(rng.uniform(0.7, 1.0)),
                      "bumps": [[float(v) for v in rng.normal(0.0, 1.0, 3)]
                                + [float(rng.uniform(0.05, 0.2))] for _ in range(8)]}
            leaves = Material("matte", jitter_color(rng, (0.045, 0.09, 0.025), 0.25))
            trunk = Material("matte", jitter_color(rng, (0.08, 0.05, 0.03), 0.2))
            inside = build.z_min_m <= z <= build.z_max_m and not in_cross_street(street, z, 1.5)
            if inside and build.placer.reserve(x, z, 0.35, 0.35, 0.0):
                build.objects.append(SceneObject(build.new_id(), None, "vegetation",
                                                 Pose((x, build.curb_m, z), 0.0), params=params,
                                                 materials={"leaves": leaves, "trunk": trunk}))
            z += spacing


def add_context(build: SceneBuilder, context_cfg: Mapping, car_cfg: Mapping) -> None:
    """All street context of the ``context`` section, in a fixed order: traffic lights,
    parked rows, bike racks (and their bicycles), bollards, fences, street trees, sign
    poles. Placed before the other objects, which fill the free spots around them."""
    rng = build.rng
    if context_cfg["traffic_lights"]:
        add_traffic_lights(build)
    add_parked_rows(build, count_in(rng, context_cfg["parked_rows"]),
                    context_cfg["parked_row_cars"], car_cfg)
    add_bike_racks(build, count_in(rng, context_cfg["bike_racks"]),
                   context_cfg["bicycles_per_rack"])
    add_bollard_rows(build, count_in(rng, context_cfg["bollard_rows"]))
    add_fences(build, count_in(rng, context_cfg["fences"]))
    add_street_trees(build, context_cfg["street_trees_probability"],
                     context_cfg["street_tree_spacing_m"])
    add_sign_poles(build, count_in(rng, context_cfg["sign_poles"]))
