"""Scene description, config validation, seeded sampling, assets, sky and label geometry.

No Mitsuba here: everything is numpy and runs in a few seconds.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from synth.errors import InputError
from synth.render import assets, street_layout
from synth.render.labels import footprint, instance_boxes, rasterize_triangles, view_pose
from synth.scene import (
    CLASSES,
    DEFAULT_CONFIG_PATH,
    CameraSpec,
    Material,
    Pose,
    Scene,
    SceneObject,
    default_config,
    load_scene_config,
    make_daylight,
    make_street,
    sample_scene,
    sky,
    validate_config,
)
from synth.units import luminance_cd_m2

SEEDS = range(12)


@pytest.fixture(scope="module")
def config():
    return load_scene_config()


@pytest.fixture(scope="module")
def scenes(config):
    return [sample_scene(config, np.random.default_rng(s), seed=s) for s in SEEDS]


# ------------------------------------------------------------------ config
def test_default_yaml_spells_out_the_builtin_defaults():
    assert DEFAULT_CONFIG_PATH.is_file()
    assert load_scene_config(DEFAULT_CONFIG_PATH) == validate_config(default_config())


@pytest.mark.parametrize("section,key,value,fragment", [
    ("camera", "f_number", [0.5, 8.0], "[0.95, 64]"),
    ("camera", "focal_length_mm", [55.0, 18.0], "min <= max"),
    ("objects", "person", {"height_m": [1.5, 3.5]}, "objects.person.height_m"),
    ("lighting", "kinds", {"sunsky": -1}, "lighting.kinds.sunsky"),
    ("lighting", "kinds", {"moonlight": 1}, "lighting.kinds.moonlight"),
    ("street", "lanes", [2.5, 3], "integers"),
    ("render", "denoise", "yes", "true or false"),
])
def test_bad_value_names_key_value_and_range(tmp_path, section, key, value, fragment):
    path = tmp_path / "bad.yaml"
    import yaml

    path.write_text(yaml.safe_dump({section: {key: value}}))
    with pytest.raises(InputError) as err:
        load_scene_config(path)
    msg = str(err.value)
    assert str(path) in msg and fragment in msg
    assert f"{section}.{key}" in msg
    assert "allowed" in msg


def test_unknown_key_is_rejected_and_foreign_sections_pass_through():
    with pytest.raises(InputError, match=r"unknown key camera\.fstop"):
        validate_config({"camera": {"fstop": 4}})
    exposure = {"mode": "auto", "iso": [100, 6400], "anything": {"nested": [1, 2]}}
    cfg = validate_config({"exposure": exposure, "camera": {"f_number": 4}})
    assert cfg["exposure"] == exposure and cfg["camera"]["f_number"] == [4.0, 4.0]


def test_bad_yaml_and_missing_file(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("camera: [1, 2\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_scene_config(bad)
    with pytest.raises(InputError, match="cannot read"):
        load_scene_config(tmp_path / "missing.yaml")


# ------------------------------------------------------------------ sampling
def test_same_seed_same_scene_different_seed_different(config, scenes):
    again = sample_scene(config, np.random.default_rng(3), seed=3)
    assert again == scenes[3]
    assert json.dumps(again.to_dict()) == json.dumps(scenes[3].to_dict())
    dumps = {json.dumps(s.to_dict(), sort_keys=True) for s in scenes}
    assert len(dumps) == len(scenes)


def test_json_round_trip(scenes):
    for s in scenes:
        text = json.dumps(s.to_dict())
        back = Scene.from_dict(json.loads(text))
        assert back == s
        d = json.loads(text)
        d["render"] = {"spp": 4}  # scene.json carries the renderer's stats too
        assert Scene.from_dict(d) == s
    with pytest.raises(InputError):
        Scene.from_dict({"objects": []})


def test_sampled_scenes_are_plausible(config, scenes):
    kinds, modes, lux = set(), set(), []
    totals = {c: 0 for c in CLASSES}
    for s in scenes:
        ids = [o.id for o in s.objects]
        assert ids == list(range(1, len(ids) + 1))  # 1-based instance ids
        summ = s.summary()
        kinds.add(summ["lighting"])
        modes.add(summ["camera_mode"])
        lux.append(s.lighting.illuminance_lux + (s.lighting.lamp_illuminance_lux or 0.0))
        for c in CLASSES:
            totals[c] += summ["counts"][c]
        for o in s.targets():
            assert s.camera.in_view(np.asarray(o.pose.position_m) + [0, 0.5, 0], -0.1)
            if o.cls == "person":
                assert 1.5 <= o.params["height_m"] <= 1.95
            if o.rides is not None:  # a rider is a person on a bicycle of the same scene
                bike = s.object(o.rides)
                assert o.cls == "person" and bike.cls == "bicycle"
                assert o.velocity_m_s == bike.velocity_m_s and o.pose == bike.pose
        cam = s.camera
        if cam.mode == "car_mounted":
            assert 1.2 <= cam.position_m[1] <= 1.6
        assert 18.0 <= cam.focal_length_mm <= 55.0 and 2.8 <= cam.f_number <= 16.0
        assert cam.sensor_width_mm == 23.2 and cam.sensor_height_mm == 15.4
    assert totals["car"] > 0 and totals["person"] > 0 and totals["bicycle"] > 0
    assert modes == {"car_mounted", "handheld"}
    assert len(kinds) >= 2
    assert all(x > 0 for x in lux)


def _lighting(**lighting):
    cfg = validate_config({"lighting": lighting})
    return sample_scene(cfg, np.random.default_rng(0), seed=0).lighting


def test_lighting_spans_four_decades():
    noon = _lighting(kinds={"sunsky": 1.0}, sun_elevation_deg=75.0)
    dusk = _lighting(kinds={"sunsky": 1.0}, sun_elevation_deg=-6.0)
    night = _lighting(kinds={"night": 1.0}, night_sky_luminance_cd_m2=0.001)
    overcast = _lighting(kinds={"overcast": 1.0}, overcast_illuminance_lux=1000.0)
    assert noon.illuminance_lux > 9e4  # noon sun + sky on a horizontal plane (~1e5 lux)
    assert 2.0 < dusk.illuminance_lux < 5.0 and not dusk.has_sun  # civil twilight
    assert math.log10(noon.illuminance_lux / dusk.illuminance_lux) >= 4.0
    assert overcast.illuminance_lux == pytest.approx(1000.0)
    assert night.illuminance_lux < 0.01  # sky glow alone
    assert night.lamps_on and dusk.lamps_on and not noon.lamps_on
    assert 5.0 < night.lamp_illuminance_lux < 100.0  # under a street lamp


def test_night_scenes_have_lamps_and_headlights():
    cfg = validate_config({"lighting": {"kinds": {"night": 1.0}},
                           "objects": {"car": {"count": [4, 4], "moving_fraction": 1.0}}})
    s = sample_scene(cfg, np.random.default_rng(0), seed=0)
    assert s.lighting.lamps_on
    lenses = [o for o in s.objects if o.asset == "street_lamp"]
    assert lenses and all(o.materials["lens"].emission is not None for o in lenses)
    cars = [o for o in s.objects if o.cls == "car"]
    assert len(s.lighting.spots) == 2 * len(cars)  # two headlight beams per car
    assert all(o.materials["headlight"].emission is not None for o in cars)
    # Headlight luminous intensity in candela matches its radiometric intensity.
    sp = s.lighting.spots[0]
    assert float(luminance_cd_m2(np.asarray(sp.intensity))) == pytest.approx(sp.intensity_cd, rel=1e-9)


def test_with_camera_and_camera_validation(scenes):
    s = scenes[0]
    old = (s.camera.f_number, s.camera.exposure_time_s)
    new = (old[0] * 2, old[1] / 2)
    t = s.with_camera(f_number=new[0], exposure_time_s=new[1])
    assert (t.camera.f_number, t.camera.exposure_time_s) == new
    assert (s.camera.f_number, s.camera.exposure_time_s) == old  # a copy: s is unchanged
    assert t.objects is s.objects and t.camera.focal_length_mm == s.camera.focal_length_mm
    with pytest.raises(InputError, match="f_number"):
        s.with_camera(f_number=0.0)
    with pytest.raises(InputError, match="unknown camera field"):
        s.with_camera(iso=100)
    cam = CameraSpec(focal_length_mm=50.0, f_number=2.0, position_m=(0, 1, 0), look_at_m=(0, 1, 5))
    assert cam.aperture_radius_m == pytest.approx(0.0125)  # f / (2 N), metres
    with pytest.raises(InputError):
        CameraSpec(focal_length_mm=50.0, position_m=(0, 1, 0), look_at_m=(0, 1, 0))


def test_projection_centre_and_scale():
    cam = CameraSpec(focal_length_mm=23.2, f_number=8.0, position_m=(0, 1.5, 0),
                     look_at_m=(0, 1.5, 10))
    uv, depth = cam.project(np.array([[0, 1.5, 10.0], [1.0, 2.5, 10.0]]), 600, 400)
    assert uv[0].tolist() == [300.0, 200.0] and depth[0] == 10.0
    # focal length = sensor width: a point 1 m off-axis at 10 m lands 60 px off centre;
    # +x world is to the left when looking down +z with y up; +y is up (smaller row).
    assert uv[1] == pytest.approx([240.0, 140.0])


# ------------------------------------------------------------------ assets
def test_closed_meshes_face_outward():
    prims = [
        assets.box((1, 2, 3), (1, 2, 3)),
        assets.frustum((0, 0, 0), (0.3, 1, 0.2), 0.2, 0.1, n=7),
        assets.ellipsoid((0, 1, 0), (1, 0.5, 0.7)),
        assets.torus((0, 0.3, 0), (1, 0, 0), 0.3, 0.02),
        assets.prism_x(np.array([(0, 0), (2, 0), (2.2, 0.5), (1, 1), (-0.2, 0.6)]), -0.5, 0.5),
        assets.segment_box((0, 0, 0), (0.2, 1, 0.1), (1, 0, 0), 0.3, 0.2, 0.25, 0.1),
    ]
    for v, f in prims:
        assert assets.signed_volume(v, f) > 0
    torus_v = assets.signed_volume(*assets.torus((0, 0, 0), (0, 0, 1), 1.0, 0.1, nu=96, nv=32))
    assert torus_v == pytest.approx(2 * math.pi ** 2 * 0.01, rel=0.01)


def test_object_meshes_match_their_parameters(scenes):
    heights = []
    for s in scenes:
        for o in s.objects:
            parts = assets.object_mesh(o)
            assert set(parts) <= set(o.materials)
            v = np.concatenate([p[0] for p in parts.values()])
            assert np.isfinite(v).all()
            if o.cls == "car":
                local = (v - np.asarray(o.pose.position_m)) @ assets.rot_y(o.pose.yaw_deg)
                length = local[:, 2].max() - local[:, 2].min()
                assert abs(length - o.params["length_m"]) < 0.1
                assert abs(v[:, 1].max() - o.params["height_m"]) < 0.08
                assert v[:, 1].min() >= -1e-9  # wheels on the ground, not below
                assert set(parts) >= {"body", "glass", "tyre", "rim", "headlight"}
            if o.cls == "person" and o.rides is None:
                top = v[:, 1].max() - o.pose.position_m[1]
                heights.append(top / o.params["height_m"])
            if o.cls == "bicycle":
                assert set(parts) >= {"frame", "tyre", "metal"}
                r = o.params["wheel_radius_m"]
                assert v[:, 1].max() - o.pose.position_m[1] > 2 * r  # handlebar above wheels
    assert heights and all(0.93 < h < 1.07 for h in heights)


def test_three_car_styles_have_distinct_shapes():
    rng = np.random.default_rng(0)
    from synth.scene.objects import sample_car_shape

    dims = {st: sample_car_shape(rng, st) for st in ("sedan", "suv", "van")}
    assert dims["sedan"]["height_m"] < dims["suv"]["height_m"] < dims["van"]["height_m"]
    assert dims["van"]["cabin_end"] - dims["van"]["cabin_start"] > \
        dims["sedan"]["cabin_end"] - dims["sedan"]["cabin_start"]


def test_walking_and_standing_postures_differ():
    p = {"height_m": 1.8, "posture": "standing", "phase": 1.0, "stride": 1.0, "build": 1.0,
         "shoulder": 0.24, "arm_spread_deg": 6.0, "sleeves": "long", "legwear": "trousers",
         "hair": "short", "backpack": False, "head_scale": 1.0}
    stand = assets.person_joints(p)
    walk = assets.person_joints({**p, "posture": "walking"})
    assert abs(stand["ankle_left"][2] - stand["ankle_right"][2]) < 1e-6
    assert abs(walk["ankle_left"][2] - walk["ankle_right"][2]) > 0.2  # stride
    assert min(walk["ankle_left"][1], walk["ankle_right"][1]) == pytest.approx(0.045 * 1.8)


# ------------------------------------------------------------------ sky and units
def test_sky_bitmap_has_the_requested_illuminance_and_sun_is_physical():
    for kind in ("clear", "overcast", "night"):
        bm = sky.sky_bitmap(kind, 30.0, 120.0, 5000.0)
        assert sky.horizontal_illuminance_of_latlong(bm.astype(np.float64)) == pytest.approx(5000.0, rel=1e-4)
    noon = make_daylight(60.0)
    assert 9e4 < noon.illuminance_lux < 1.2e5
    dusk = sky.sun_irradiance(3.0)
    assert dusk[0] > dusk[1] > dusk[2]  # a low sun is red
    assert sky.illuminance_lux(sky.sun_irradiance(3.0)) < 0.05 * noon.sun_illuminance_lux


def test_clear_sky_is_brightest_near_the_sun():
    bm = sky.sky_bitmap("clear", 30.0, 90.0, 10000.0)
    dirs = sky.latlong_directions(*bm.shape[:2])
    y = luminance_cd_m2(bm)
    sun = sky.direction(30.0, 90.0)
    near = (dirs @ sun) > 0.98
    opposite = (dirs @ sun) < -0.5
    assert y[near].mean() > 3 * y[opposite & (dirs[..., 1] > 0.2)].mean()


# ------------------------------------------------------------------ label geometry
def test_rasterizer_matches_brute_force_pixel_centres():
    rng = np.random.default_rng(1)
    w, h = 40, 30
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    for _ in range(100):
        tri = rng.uniform([-5, -5], [w + 5, h + 5], (3, 2))
        e = [(b[0] - a[0]) * (ys - a[1]) - (b[1] - a[1]) * (xs - a[0])
             for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))]
        inside = ((e[0] > 0) & (e[1] > 0) & (e[2] > 0)) | ((e[0] < 0) & (e[1] < 0) & (e[2] < 0))
        assert (rasterize_triangles(tri[None], w, h) == inside).all()


def test_instance_boxes_are_tight_edge_coordinates():
    ids = np.zeros((10, 12), np.uint16)
    ids[2:5, 3:9] = 4
    ids[9, 11] = 2
    assert instance_boxes(ids) == {4: ([3, 2, 9, 5], 18), 2: ([11, 9, 12, 10], 1)}


def test_footprint_and_pose_of_a_box():
    cam = CameraSpec(focal_length_mm=30.0, f_number=8.0, position_m=(0, 1.5, 0), look_at_m=(0, 1.0, 10))
    obj = SceneObject(1, "car", "box", Pose((0.5, 0.0, 10.0), 0.0),
                      params={"size_m": [1.8, 1.4, 4.2], "shape": "box"},
                      materials={"surface": Material("matte", (0.5, 0.5, 0.5))})
    fp = footprint(list(assets.object_mesh(obj).values()), cam, 96, 64)
    assert fp.pixels > 100 and not fp.truncated
    assert view_pose(obj, cam) == "Rear"
    towards = SceneObject(2, "car", "box", Pose((0.5, 0.0, 10.0), 180.0),
                          params=obj.params, materials=obj.materials)
    assert view_pose(towards, cam) == "Frontal"
    near = SceneObject(3, "car", "box", Pose((0.0, 0.0, 2.0), 0.0),
                       params={"size_m": [4.0, 3.0, 1.0], "shape": "box"}, materials=obj.materials)
    assert footprint(list(assets.object_mesh(near).values()), cam, 96, 64).truncated


def test_hand_built_scene_helpers():
    st = make_street()
    parts = street_layout.street_mesh(st)
    assert set(parts) <= set(st.materials)
    v, _ = parts["asphalt"]
    assert v[:, 0].max() == pytest.approx(st.road_width_m / 2)
