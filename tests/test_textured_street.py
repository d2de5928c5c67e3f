"""The textured street follows the flat layout mesh (issue 22): a cross street keeps its
asphalt, sidewalks stop at it, plain and sloped streets keep their footprint. Numpy only
(no renders)."""

from __future__ import annotations

import numpy as np
import pytest

from synth.render import street_layout, texturing
from synth.scene import make_street

CROSS = {"z_m": 30.0, "width_m": 8.0, "sidewalk_width_m": 3.0, "half_length_m": 150.0}
CROSSWALKS = [[-3.2, 3.2, 23.0, 26.0, "x"]]


def intersection_street(grade: float = 0.0):
    layout = {"cross_street": dict(CROSS), "crosswalks": CROSSWALKS, "parking_rows": []}
    if grade:
        layout["grade"] = grade
    return make_street(layout=layout)


def tris_xz(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Triangles (M x 3 x 2) projected on x/z."""
    return v[f][:, :, [0, 2]]


def pieces_tris(pieces) -> np.ndarray:
    return np.concatenate([tris_xz(p.vertices, p.faces) for p in pieces])


def area(tris: np.ndarray) -> float:
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    return float(np.abs(cross).sum() / 2)


def covered(tris: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether each point (P x 2) lies in any triangle (M x 3 x 2)."""
    out = np.zeros(len(points), bool)
    lo, hi = tris.min(axis=1), tris.max(axis=1)
    for tri, tl, th in zip(tris, lo, hi, strict=True):
        near = ~out & (points >= tl).all(axis=1) & (points <= th).all(axis=1)
        if not near.any():
            continue
        p = points[near]
        a, b, c = tri
        d = [(q2 - q1)[0] * (p - q1)[:, 1] - (q2 - q1)[1] * (p - q1)[:, 0]
             for q1, q2 in ((a, b), (b, c), (c, a))]
        inside = ((d[0] >= 0) & (d[1] >= 0) & (d[2] >= 0)) | ((d[0] <= 0) & (d[1] <= 0) & (d[2] <= 0))
        out[np.flatnonzero(near)[inside]] = True
    return out


def sample_points(street) -> np.ndarray:
    """A 0.5 m lattice over the intersection and beyond, off every mesh edge."""
    xs = np.arange(-40.0, 40.0, 0.5) + 0.137
    zs = np.arange(street.z_start_m, 60.0, 0.5) + 0.113
    return np.stack(np.meshgrid(xs, zs), axis=-1).reshape(-1, 2)


def textured(street):
    return texturing.street_pieces(street, np.random.default_rng(7))


@pytest.mark.parametrize("grade", [0.0, 0.05])
def test_textured_asphalt_covers_the_flat_layout_asphalt_and_the_cross_street(grade):
    street = intersection_street(grade)
    flat = tris_xz(*street_layout.street_mesh(street)["asphalt"])
    cells = pieces_tris(textured(street)["asphalt"])
    # Cells do not overlap and cover the flat asphalt: equal area (to a millionth of a
    # cell) and equal cover of every lattice point.
    assert area(cells) == pytest.approx(area(flat), abs=1e-6 * texturing.ASPHALT_CELL_M ** 2)
    points = sample_points(street)
    assert (covered(cells, points) == covered(flat, points)).all()
    in_cross = np.array([[20.0, CROSS["z_m"]], [-100.0, CROSS["z_m"] + 1.0], [0.0, CROSS["z_m"]]])
    assert covered(cells, in_cross).all()


@pytest.mark.parametrize("grade", [0.0, 0.05])
def test_no_textured_sidewalk_vertex_lies_in_the_cross_street(grade):
    street = intersection_street(grade)
    pieces = textured(street)["sidewalk"]
    v = np.concatenate([p.vertices for p in pieces])
    assert not (np.abs(v[:, 2] - CROSS["z_m"]) < CROSS["width_m"] / 2 - 1e-6).any()
    # The paver tops cover the flat sidewalk boxes' tops: the cross street's sidewalks too.
    flat_v, flat_f = street_layout.flat_street_mesh(street)["sidewalk"]  # before the slope
    tops = flat_f[np.isclose(flat_v[flat_f][:, :, 1], street.curb_height_m).all(axis=1)]
    pavers = [p for p in pieces if p.tile is not None]
    assert area(pieces_tris(pavers)) == pytest.approx(area(tris_xz(flat_v, tops)),
                                                      abs=1e-6 * texturing.PAVER_CELL_M ** 2)
    assert covered(pieces_tris(pavers), np.array([[60.0, CROSS["z_m"] + 5.0]])).all()


@pytest.mark.parametrize("layout", [{}, {"crosswalks": CROSSWALKS, "parking_rows": []},
                                    {"crosswalks": [], "grade": 0.04}])
def test_a_street_without_a_cross_street_keeps_its_footprint(layout):
    street = make_street(layout=layout)
    hw, sw = street.road_width_m / 2, street.sidewalk_width_m
    z0, z1 = street.z_start_m, street.z_start_m + street.length_m
    pieces = textured(street)
    cells = pieces_tris(pieces["asphalt"])
    assert area(cells) == pytest.approx(2 * hw * (z1 - z0), abs=1e-6 * texturing.ASPHALT_CELL_M ** 2)
    assert np.allclose([cells[..., 0].min(), cells[..., 0].max(), cells[..., 1].min(),
                        cells[..., 1].max()], [-hw, hw, z0, z1])
    pavers = pieces_tris([p for p in pieces["sidewalk"] if p.tile is not None])
    assert area(pavers) == pytest.approx(2 * sw * (z1 - z0), abs=1e-6 * texturing.PAVER_CELL_M ** 2)
    grade = layout.get("grade", 0.0)
    for p in pieces["asphalt"]:  # on the slope, where the flat mesh is
        assert np.allclose(p.vertices[:, 1], grade * p.vertices[:, 2])


def test_sidewalk_boxes_lose_only_their_top_and_buildings_only_their_front():
    from synth.render.primitives import box

    v, f = box((0.0, 0.5, 0.0), (2.0, 1.0, 4.0))
    for axis in (1, 2):
        kept = texturing.without_face(v, f, axis, 1.0)
        centres = v[kept].mean(axis=1)
        assert len(kept) == 10 and not np.isclose(centres[:, axis], v[:, axis].max()).any()
