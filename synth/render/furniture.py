"""Street furniture meshes made in code (numpy only): traffic lights, signs on poles,
bollard rows, fences / railings and bike racks (:mod:`synth.scene.context` places them).

One asset kind, ``furniture`` (:func:`synth.render.assets.object_mesh` dispatches to
:func:`furniture_mesh`), whose ``params["kind"]`` picks the builder. Like every builder of
:mod:`synth.render.assets`, each is a pure function of the object's ``params`` and returns
``{part: (vertices N x 3, faces M x 3)}`` in the object's local frame (origin on the
ground, ``+y`` up, ``+z`` the front: a traffic light's lenses, a sign's face), faces wound
outward. Rows (bollards, fence posts, rack hoops) run along the local ``z`` axis, centred.

>>> parts = furniture_mesh({"kind": "bollards", "count": 3, "spacing_m": 1.5,
...                         "height_m": 0.9, "radius_m": 0.1})
>>> v, f = parts["post"]
>>> [round(float(x), 3) for x in (v[:, 2].min(), v[:, 2].max(), v[:, 1].max())]
[-1.6, 1.6, 0.92]
>>> sorted(rack_hoop_z_m({"hoops": 3, "spacing_m": 0.9}))
[-0.9, 0.0, 0.9]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np

from .primitives import Mesh, MeshBuilder, box, frustum, prism_x, rot_y


def row_z_m(count: int, spacing_m: float) -> list[float]:
    """Centres along local ``z`` of ``count`` items ``spacing_m`` apart, centred on 0."""
    return [(k - (count - 1) / 2) * spacing_m for k in range(int(count))]


def rack_hoop_z_m(p: Mapping) -> list[float]:
    """Local ``z`` of each hoop of a bike rack (its plane is the local ``x``-``y`` plane)."""
    return row_z_m(p["hoops"], p["spacing_m"])


def build_traffic_light(p: Mapping) -> dict[str, Mesh]:
    """Pole, a housing on top (front +z) with red, amber and green lenses under visors;
    parts ``pole``, ``housing``, ``lens_red``, ``lens_amber``, ``lens_green``."""
    mb = MeshBuilder()
    h, r = p["height_m"], p["radius_m"]
    hw, hh, hd = p["housing_size_m"]
    mb.add("pole", frustum((0, 0, 0), (0, h, 0), r * 1.2, r, n=10))
    centre_z = r + hd / 2
    mb.add("housing", box((0.0, h + hh / 2, centre_z), (hw, hh, hd)))
    lens_r = min(hw, hh / 3) * 0.36
    front_z = centre_z + hd / 2
    for k, part in enumerate(("lens_red", "lens_amber", "lens_green")):
        y = h + hh * (5 - 2 * k) / 6
        mb.add(part, frustum((0, y, front_z - 0.005), (0, y, front_z + 0.012), lens_r, lens_r,
                             n=14))
        mb.add("housing", box((0.0, y + lens_r * 1.05, front_z + 0.06), (lens_r * 2.4, 0.012,
                                                                           0.12)))
    return mb.build()


def _sign_plate(shape: str, size_m: float, y: float, z0: float, z1: float) -> Mesh:
    """A sign plate facing +z, ``size_m`` across, centred at height ``y``."""
    if shape == "triangle":  # pointing down (yield)
        half = size_m / 2
        profile = np.array([[-half, y + half * 0.58], [half, y + half * 0.58],
                            [0.0, y - half * 1.15]])
        v, f = prism_x(profile, -z1, -z0)  # extruded along x, then turned so x -> -z
        return v @ rot_y(90.0).T, f
    if shape == "rect":
        return box((0.0, y, (z0 + z1) / 2), (size_m * 0.8, size_m, z1 - z0))
    sides = {"disc": 20, "octagon": 8, "diamond": 4}[shape]
    return frustum((0, y, z0), (0, y, z1), size_m / 2, size_m / 2, n=sides)


def build_sign_pole(p: Mapping) -> dict[str, Mesh]:
    """A post with one or two sign plates at the top (front +z); parts ``pole``,
    ``sign`` (the face) and ``sign_back``."""
    mb = MeshBuilder()
    h, r = p["height_m"], p["radius_m"]
    mb.add("pole", frustum((0, 0, 0), (0, h, 0), r, r, n=8))
    y = h - p["sign_size_m"] / 2
    for k, shape in enumerate(p["shapes"]):
        size_m = p["sign_size_m"] * (1.0 if k == 0 else 0.8)
        yk = y - k * (p["sign_size_m"] * 0.5 + size_m * 0.5 + 0.08)
        mb.add("sign_back", _sign_plate(shape, size_m, yk, r, r + 0.02))
        mb.add("sign", _sign_plate(shape, size_m * 0.96, yk, r + 0.02, r + 0.026))
    return mb.build()


def build_bollards(p: Mapping) -> dict[str, Mesh]:
    """A row of bollards (posts with a cap) along local z; parts ``post`` and ``band``
    (a reflective ring near the top)."""
    mb = MeshBuilder()
    h, r = p["height_m"], p["radius_m"]
    for z in row_z_m(p["count"], p["spacing_m"]):
        mb.add("post", frustum((0, 0, z), (0, h, z), r, r * 0.95, n=12))
        mb.add("post", frustum((0, h, z), (0, h + 0.02, z), r * 0.95, r * 0.6, n=12))
        mb.add("band", frustum((0, h * 0.78, z), (0, h * 0.86, z), r * 1.01, r * 1.01, n=12,
                               caps=False))
    return mb.build()


def build_fence(p: Mapping) -> dict[str, Mesh]:
    """A railing ``length_m`` long along local z: posts, a top and a middle rail and
    (``balusters``) vertical bars between them; one part, ``metal``."""
    mb = MeshBuilder()
    length_m, h = p["length_m"], p["height_m"]
    posts = max(2, int(math.ceil(length_m / p["post_spacing_m"])) + 1)
    spacing_m = length_m / (posts - 1)
    for z in row_z_m(posts, spacing_m):
        mb.add("metal", box((0.0, h / 2, z), (0.05, h, 0.05)))
    for y in (h - 0.03, h * 0.45):
        mb.add("metal", box((0.0, y, 0.0), (0.04, 0.04, length_m)))
    if p.get("balusters"):
        bars = max(2, int(length_m / 0.13))
        for z in row_z_m(bars, length_m / bars):
            mb.add("metal", box((0.0, h * 0.72, z), (0.016, h * 0.55, 0.016)))
    return mb.build()


def build_bike_rack(p: Mapping) -> dict[str, Mesh]:
    """Inverted-U hoops (each in the local x-y plane, ``width_m`` wide) at
    :func:`rack_hoop_z_m`; one part, ``metal``."""
    mb = MeshBuilder()
    w, h, r = p["width_m"], p["height_m"], p["tube_radius_m"]
    bend_r = w / 2
    for z in rack_hoop_z_m(p):
        for side in (-1.0, 1.0):
            mb.add("metal", frustum((side * bend_r, 0, z), (side * bend_r, h - bend_r, z),
                                    r, r, n=8))
        steps = 8
        angles = np.linspace(0.0, math.pi, steps + 1)
        pts = [(bend_r * math.cos(a), h - bend_r + bend_r * math.sin(a), z) for a in angles]
        for a, b in zip(pts[:-1], pts[1:]):
            mb.add("metal", frustum(a, b, r, r, n=8))
    return mb.build()


FURNITURE_BUILDERS: dict[str, Callable[[Mapping], dict[str, Mesh]]] = {
    "traffic_light": build_traffic_light,
    "sign_pole": build_sign_pole,
    "bollards": build_bollards,
    "fence": build_fence,
    "bike_rack": build_bike_rack,
}


def furniture_mesh(p: Mapping) -> dict[str, Mesh]:
    """The meshes of a ``furniture`` object by ``params["kind"]``
    (:data:`FURNITURE_BUILDERS`); ValueError naming an unknown kind."""
    try:
        builder = FURNITURE_BUILDERS[p["kind"]]
    except KeyError:
        raise ValueError(f"unknown furniture kind {p.get('kind')!r}; known: "
                         f"{', '.join(FURNITURE_BUILDERS)}") from None
    return builder(p)
