"""The street mesh of a street with a layout (:attr:`synth.scene.Street.layout`, drawn by
:mod:`synth.scene.context`): straight pieces built by :func:`synth.render.assets.straight_street_mesh`
(so they look like the plain street), the asphalt of the intersection, zebra crosswalks
and parking-bay markings.

Layout keys (all in world metres): ``cross_street`` (optional: ``z_m`` its axis,
``width_m``, ``sidewalk_width_m``, ``half_length_m`` how far it runs to each side of the
street's axis), ``crosswalks`` (``[x0, x1, z0, z1, axis]``, ``axis`` the walking
direction, ``"x"`` across the street, ``"z"`` across the cross street) and
``parking_rows`` (``side`` +1 / -1, ``boundaries_z_m`` the bay ends, ``width_m``).

>>> from synth.scene import make_street
>>> s = make_street(layout={"crosswalks": [[-3.2, 3.2, 10.0, 13.0, "x"]],
...                         "parking_rows": []})
>>> parts = layout_street_mesh(s)
>>> sorted(parts)
['asphalt', 'curb', 'ground', 'marking', 'sidewalk']
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from .assets import straight_street_mesh
from .primitives import Mesh, MeshBuilder, flat_rect_y, rot_y

#: Height of painted markings above the asphalt (m), a little above the lane lines'.
PAINT_Y_M = 0.005


def _piece(street, z_start_m: float, z_end_m: float) -> dict[str, Mesh]:
    """The plain street between two ``z`` (no layout, no crosswalk of its own)."""
    plain = dataclasses.replace(street, layout={}, crosswalk_z_m=None, z_start_m=z_start_m,
                                length_m=z_end_m - z_start_m)
    return straight_street_mesh(plain)


def _add(mb: MeshBuilder, parts: Mapping[str, Mesh], keep_ground: bool,
         rot: np.ndarray | None = None, shift=(0.0, 0.0, 0.0)) -> None:
    for name, (v, f) in parts.items():
        if name == "ground" and not keep_ground:
            continue
        if rot is not None:
            v = v @ rot.T
        mb.add(name, (v + np.asarray(shift), f))


def _cross_street(mb: MeshBuilder, street, cross: Mapping) -> None:
    """The cross street on both sides of the street (pieces of a two-lane street turned
    to run along ``x``) and the asphalt where they meet."""
    half_m = street.road_width_m / 2 + street.sidewalk_width_m
    cross_street = dataclasses.replace(street, lanes=2, lane_width_m=cross["width_m"] / 2,
                                       sidewalk_width_m=cross["sidewalk_width_m"],
                                       center_line="dashed_white")
    turn = rot_y(90.0)  # local z (along the piece) -> world +x, local x -> world -z
    far_m = cross["half_length_m"]
    for z0, z1 in ((half_m, far_m), (-far_m, -half_m)):
        _add(mb, _piece(cross_street, z0, z1), False, turn, (0.0, 0.0, cross["z_m"]))
    zc, w = cross["z_m"], cross["width_m"]
    mb.add("asphalt", flat_rect_y(-half_m, half_m, zc - w / 2, zc + w / 2, 0.0))


def _crosswalk(mb: MeshBuilder, x0, x1, z0, z1, axis: str) -> None:
    """Zebra stripes 0.5 m wide, 1 m apart, across the walking direction ``axis``."""
    if axis == "x":
        x = x0 + 0.3
        while x + 0.5 <= x1 - 0.2:
            mb.add("marking", flat_rect_y(x, x + 0.5, z0, z1, PAINT_Y_M))
            x += 1.0
        return
    z = z0 + 0.3
    while z + 0.5 <= z1 - 0.2:
        mb.add("marking", flat_rect_y(x0, x1, z, z + 0.5, PAINT_Y_M))
        z += 1.0


def _parking_row(mb: MeshBuilder, street, row: Mapping) -> None:
    """Bay ends (short lines from the edge line out into the lane) and the row's inner
    line."""
    side, width_m = float(row["side"]), float(row["width_m"])
    edge_m = street.road_width_m / 2 - 0.35
    xa, xb = sorted((side * edge_m, side * (street.road_width_m / 2 - width_m)))
    for z in row["boundaries_z_m"]:
        mb.add("marking", flat_rect_y(xa, xb, z - 0.06, z + 0.06, PAINT_Y_M))
    zs = row["boundaries_z_m"]
    inner = side * (street.road_width_m / 2 - width_m)
    mb.add("marking", flat_rect_y(inner - 0.05, inner + 0.05, min(zs), max(zs), PAINT_Y_M))


def layout_street_mesh(street) -> dict[str, Mesh]:
    """World-space meshes (part -> ``(V, F)``) of a street with a layout: the plain
    street in pieces around the cross street, the cross street, crosswalks and parking
    bays. Part names are keys of ``street.materials``."""
    layout = street.layout
    mb = MeshBuilder()
    z_end_m = street.z_start_m + street.length_m
    cross = layout.get("cross_street")
    if cross is None:
        _add(mb, _piece(street, street.z_start_m, z_end_m), True)
    else:
        zc, w = cross["z_m"], cross["width_m"]
        _add(mb, _piece(street, street.z_start_m, zc - w / 2), True)
        _add(mb, _piece(street, zc + w / 2, z_end_m), False)
        _cross_street(mb, street, cross)
    for x0, x1, z0, z1, axis in layout.get("crosswalks", []):
        _crosswalk(mb, x0, x1, z0, z1, axis)
    for row in layout.get("parking_rows", []):
        _parking_row(mb, street, row)
    return mb.build()


def slope_vertices(street, v: np.ndarray) -> np.ndarray:
    """Flat street vertices (N x 3) on the street's slope: ``y + grade * z``
    (:mod:`synth.scene.terrain`; unchanged, the same array, on a flat street)."""
    grade = float(street.layout.get("grade", 0.0)) if street.layout else 0.0
    if grade == 0.0:
        return v
    out = np.array(v, dtype=np.float64)
    out[:, 1] += grade * out[:, 2]
    return out


def flat_street_mesh(street) -> dict[str, Mesh]:
    """World-space meshes of the street before its slope: :func:`layout_street_mesh` when
    the street has a layout, else the straight street of
    :func:`synth.render.assets.straight_street_mesh`. Its ``asphalt`` is made of flat
    rectangles (4 vertices each) and its ``sidewalk`` of axis-aligned boxes (24 vertices
    each), concatenated in build order (:func:`synth.render.texturing.street_pieces`
    textures them one by one)."""
    return layout_street_mesh(street) if street.layout else straight_street_mesh(street)


def street_mesh(street) -> dict[str, Mesh]:
    """World-space meshes of the street's road, markings, curbs, sidewalks and ground
    (:func:`flat_street_mesh`) on a sloped street's slope."""
    return {name: (slope_vertices(street, v), f) for name, (v, f) in flat_street_mesh(street).items()}
