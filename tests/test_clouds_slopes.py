"""Clouds in the sky and sloped streets (issue 22 part 3; ``context.clouds`` and
``context.slope``, :mod:`synth.scene.clouds`, :mod:`synth.scene.terrain`): optional
subsections that change nothing without them (bench v2 keeps its config and scenes), a
cloudy sky keeps the lighting model's illuminance, sloped scenes stand on the slope, and
labels stay exact. Renders are tiny (96 x 64, 2 spp, no denoiser)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from rawsight_format.jsonio import json_bytes
from synth.errors import InputError
from synth.render import assets, street_layout
from synth.scene import Scene, load_scene_config, sample_scene, validate_config
from synth.scene import sky as skymod
from synth.scene.clouds import SUN_CLEARING_DEG, cloud_cover, mean_cover
from synth.scene.terrain import surface_height_m

ROOT = Path(__file__).resolve().parents[1]
#: sha256 of datasets/bench-v2.yaml's validated config (json_bytes), before clouds and
#: slopes existed (computed on main at dddc2d6).
BENCH_V2_CONFIG_SHA256 = "5230fdd554877c6a533dbcb6a6eb0b6cad4f1339c5aaed983a6fa9506ba0c519"
GRADE = 0.07
SLOPED = {"context": {"intersection_probability": 0.5, "slope": {"probability": 1.0,
                                                                  "grade": [GRADE, GRADE]},
                      "clouds": {"probability": 1.0, "cover": [0.4, 0.6]}},
          "objects": {"person": {"count": [3, 6]}, "bicycle": {"count": [1, 3]}}}
FLAT = {**SLOPED, "context": {"intersection_probability": 0.5}}


@pytest.fixture(scope="module")
def pairs():
    sloped, flat = validate_config(SLOPED), validate_config(FLAT)
    return [(sample_scene(sloped, np.random.default_rng(s), seed=s),
             sample_scene(flat, np.random.default_rng(s), seed=s)) for s in range(4)]


# --------------------------------------------------------------------------- config
def test_subsections_are_optional_and_bench_v2_is_unchanged():
    cfg = load_scene_config(ROOT / "datasets" / "bench-v2.yaml")
    assert "clouds" not in cfg["context"] and "slope" not in cfg["context"]
    assert hashlib.sha256(json_bytes(cfg)).hexdigest() == BENCH_V2_CONFIG_SHA256
    filled = validate_config({"context": {"clouds": {}, "slope": {}}})["context"]
    assert filled["clouds"]["probability"] > 0 and filled["slope"]["grade"] == [-0.08, 0.08]
    with pytest.raises(InputError, match=r"context\.slope\.grade"):
        validate_config({"context": {"slope": {"grade": [0.0, 0.4]}}})


def test_a_sloped_cloudy_scene_is_its_flat_scene_on_a_slope(pairs):
    for sloped, flat in pairs:
        assert sloped.lighting.clouds is not None and flat.lighting.clouds is None
        assert sloped.street.layout["grade"] == GRADE and "grade" not in flat.street.layout
        assert len(sloped.objects) == len(flat.objects)
        for a, b in zip(sloped.objects, flat.objects):
            (xa, ya, za), (xb, yb, zb) = a.pose.position_m, b.pose.position_m
            assert (xa, za, a.pose.yaw_deg) == (xb, zb, b.pose.yaw_deg)
            assert ya == pytest.approx(yb + surface_height_m(sloped.street, zb), abs=1e-9)
        assert "pitch_deg" not in json_bytes(flat.to_dict()).decode()
        assert sloped.summary()["street_grade"] == GRADE and "cloud_cover" in sloped.summary()
        assert not {"street_grade", "cloud_cover"} & set(flat.summary())
        d = sloped.to_dict()
        assert Scene.from_dict(d).to_dict() == d


# --------------------------------------------------------------------------- clouds
@pytest.mark.parametrize("kind,elevation_deg", [("clear", 35.0), ("clear", 4.0),
                                                ("clear", -3.0), ("overcast", 30.0),
                                                ("night", 30.0)])
def test_clouds_keep_the_sky_illuminance_and_stay_bounded(kind, elevation_deg):
    clear = skymod.sky_bitmap(kind, elevation_deg, 40.0, 8000.0, height=64, width=128)
    clouds = {"seed": 11, "cover": 0.5}
    cloudy = skymod.sky_bitmap(kind, elevation_deg, 40.0, 8000.0, height=64, width=128,
                               clouds=clouds)
    assert skymod.horizontal_illuminance_of_latlong(cloudy) == pytest.approx(8000.0, rel=1e-5)
    dirs = skymod.latlong_directions(64, 128)
    up = dirs[..., 1] > 0
    assert np.abs(cloudy[up] - clear[up]).max() > 0.05 * clear[up].max()  # clouds show
    assert cloudy[up].max() <= 2.0 * clear[up].max() and cloudy.min() > 0
    cover = cloud_cover(dirs, skymod.direction(elevation_deg, 40.0), clouds)
    assert mean_cover(cover, dirs) == pytest.approx(0.5, abs=0.05)
    again = skymod.sky_bitmap(kind, elevation_deg, 40.0, 8000.0, height=64, width=128,
                              clouds=clouds)
    assert again.tobytes() == cloudy.tobytes()
    other = skymod.sky_bitmap(kind, elevation_deg, 40.0, 8000.0, height=64, width=128,
                              clouds={"seed": 12, "cover": 0.5})
    assert other.tobytes() != cloudy.tobytes()


def test_the_sun_is_never_behind_a_cloud():
    dirs = skymod.latlong_directions(128, 256)
    sun = skymod.direction(30.0, 100.0)
    cover = cloud_cover(dirs, sun, {"seed": 2, "cover": 0.95})
    gamma_deg = np.degrees(np.arccos(np.clip(dirs @ sun, -1, 1)))
    assert (gamma_deg < SUN_CLEARING_DEG).any()
    assert cover[gamma_deg < SUN_CLEARING_DEG].max() == 0.0
    assert cover[(gamma_deg > 3 * SUN_CLEARING_DEG) & (dirs[..., 1] > 0)].mean() > 0.8


def test_brighter_clouds_towards_the_sun():
    """Clear sky: cloud texels near the sun (forward scattering) outshine those opposite."""
    dirs = skymod.latlong_directions(64, 128)
    sun = skymod.direction(25.0, 0.0)
    clouds = {"seed": 5, "cover": 0.9}
    bm = skymod.sky_bitmap("clear", 25.0, 0.0, 8000.0, height=64, width=128, clouds=clouds)
    cover = cloud_cover(dirs, sun, clouds)
    luma = bm @ np.array([0.2126, 0.7152, 0.0722])
    cos_g = dirs @ sun
    cloud = (cover > 0.99) & (dirs[..., 1] > 0.3)
    assert luma[cloud & (cos_g > 0.6)].mean() > 1.3 * luma[cloud & (cos_g < -0.3)].mean()


# --------------------------------------------------------------------------- slopes
def test_the_street_mesh_lies_on_the_slope(pairs):
    sloped, flat = pairs[0]
    a, b = street_layout.street_mesh(sloped.street), street_layout.street_mesh(flat.street)
    assert sorted(a) == sorted(b)
    for part in a:
        (va, fa), (vb, fb) = a[part], b[part]
        assert np.array_equal(fa, fb) and np.array_equal(va[:, [0, 2]], vb[:, [0, 2]])
        assert np.allclose(va[:, 1], vb[:, 1] + GRADE * vb[:, 2], atol=1e-9)


def _lowest_above_surface_m(obj, street) -> tuple[float, float]:
    """The mesh's lowest height above the sloped surface (m), and how far (m) along the
    street its vertices reach from its contact point."""
    v = np.concatenate([m[0] for m in assets.object_mesh(obj).values()])
    above = v[:, 1] - np.array([surface_height_m(street, z) for z in v[:, 2]])
    return float(above.min()), float(np.abs(v[:, 2] - obj.pose.position_m[2]).max())


def test_vehicles_and_persons_stand_on_the_sloped_ground(pairs):
    """The lowest point of every car, bicycle and person above the sloped surface equals
    its flat scene's lowest point above the flat surface: exactly (1 mm) for vehicles,
    which are tilted about their contact point; within grade x the mesh's reach along the
    street from its contact for upright pedestrians (they stay vertical)."""
    seen = set()
    for sloped, flat in pairs:
        for a, b in zip(sloped.objects, flat.objects):
            if a.cls is None:
                continue
            low_sloped, length_m = _lowest_above_surface_m(a, sloped.street)
            low_flat = float(np.concatenate([m[0] for m in assets.object_mesh(b).values()])
                             [:, 1].min())
            if a.pose.pitch_deg:
                assert low_sloped == pytest.approx(low_flat, abs=1e-3), (a.asset, a.cls)
                seen.add(f"pitched {a.cls}")
            else:
                assert abs(low_sloped - low_flat) <= GRADE * length_m + 1e-6, (a.cls, a.asset)
                seen.add(f"upright {a.cls}")
    assert {"pitched car", "pitched bicycle", "upright person"} <= seen, seen


def test_buildings_reach_the_sloped_sidewalk(pairs):
    """Upright buildings: their base reaches the sloped sidewalk at both ends (none floats
    at its downhill end) and goes no deeper than a plinth needs."""
    sloped, _ = pairs[0]
    buildings = [o for o in sloped.objects if o.asset == "building"]
    assert buildings
    curb_m = sloped.street.curb_height_m
    for o in buildings:
        v = np.concatenate([m[0] for m in assets.object_mesh(o).values()])
        base_m = float(v[:, 1].min())
        ends = [surface_height_m(sloped.street, z) + curb_m for z in (v[:, 2].min(), v[:, 2].max())]
        assert base_m <= min(ends) + 1e-9, (o.id, base_m, ends)
        assert base_m >= min(ends) - 0.1


@pytest.fixture(scope="module")
def renderer():
    from synth.render.renderer import Renderer

    return Renderer(denoise=False)


def test_sloped_labels_are_the_instance_pixel_boxes_and_render_twice_the_same(pairs, renderer):
    scene = next(s for s, _ in pairs if s.camera.mode == "car_mounted" and len(s.targets()) >= 2)
    res = renderer.render(scene, width=96, height=64, spp=2, seed=1)
    assert res.labels
    for lab in res.labels:
        ys, xs = np.nonzero(res.instances == lab["id"])
        assert lab["visible_pixels"] == len(xs)
        assert lab["box"] == [int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1]
    again = renderer.render(Scene.from_dict(scene.to_dict()), width=96, height=64, spp=2, seed=1)
    assert again.radiance.tobytes() == res.radiance.tobytes()
    assert again.instances.tobytes() == res.instances.tobytes()
