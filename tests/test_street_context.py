"""Street context (issue 22 part 3, :mod:`synth.scene.context`): the optional ``context``
section, v1 unchanged without it, determinism, objects on the right surfaces, clutter
never labelled and occluding correctly, and exact labels on library meshes it places.

Renders are tiny (96 x 64 or 64 x 48, 2 spp, no denoiser). The library test skips
without the installed asset library (fails under CI=true)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from rawsight_format.jsonio import json_bytes
from synth.errors import InputError
from synth.render import assets, street_layout
from synth.render.furniture import FURNITURE_BUILDERS, rack_hoop_z_m
from synth.scene import (
    CameraSpec,
    Material,
    Pose,
    Scene,
    SceneObject,
    load_scene_config,
    make_daylight,
    make_street,
    sample_scene,
    validate_config,
)
from synth.scene.context import crosswalk_rects, sidewalk_rects
from synth.scene.objects import person_materials, sample_person_shape

ROOT = Path(__file__).resolve().parents[1]
#: Context on, more intersections and crossing persons than the defaults (so that every
#: check below meets each case in a few seeds).
CONTEXT = {"context": {"intersection_probability": 0.7, "bike_racks": [1, 2]},
           "objects": {"person": {"count": [4, 8], "crossing_fraction": 0.4}}}
SEEDS = range(10)


@pytest.fixture(scope="module")
def scenes():
    cfg = validate_config(CONTEXT)
    return [sample_scene(cfg, np.random.default_rng(seed), seed=seed) for seed in SEEDS]


def inside(rect, x: float, z: float, pad_m: float = 1e-6) -> bool:
    return rect[0] - pad_m <= x <= rect[1] + pad_m and rect[2] - pad_m <= z <= rect[3] + pad_m


def mesh_aabb(obj) -> np.ndarray:
    v = np.concatenate([m[0] for m in assets.object_mesh(obj).values()])
    return np.array([v.min(axis=0), v.max(axis=0)])


# --------------------------------------------------------------------------- config, v1
def test_context_section_is_optional_and_validated():
    assert "context" not in validate_config({})
    assert "context" not in load_scene_config()  # scenes/street.yaml
    assert "context" not in load_scene_config(ROOT / "datasets" / "bench.yaml")
    for on in ("scenes/street-library.yaml", "datasets/bench-v2.yaml"):
        assert load_scene_config(ROOT / on)["context"]["intersection_probability"] == 0.5
    with pytest.raises(InputError, match=r"x.yaml: context.bike_racks = \[3, 1\]"):
        validate_config({"context": {"bike_racks": [3, 1]}}, "x.yaml")
    with pytest.raises(InputError, match=r"unknown key context.curves"):
        validate_config({"context": {"curves": True}}, "x.yaml")


def test_without_context_nothing_changes_and_the_dict_has_no_layout(scenes):
    v1 = load_scene_config(ROOT / "datasets" / "bench.yaml")
    plain = sample_scene(v1, np.random.default_rng(3), seed=3)
    assert "layout" not in plain.to_dict()["street"]
    assert not any(o.asset == "furniture" for o in plain.objects)
    for scene in scenes[:3]:
        assert "layout" in scene.to_dict()["street"]
        assert Scene.from_dict(scene.to_dict()) == scene


def test_same_seed_same_scene_and_street_mesh(scenes):
    cfg = validate_config(CONTEXT)
    again = sample_scene(cfg, np.random.default_rng(4), seed=4)
    assert json_bytes(again.to_dict()) == json_bytes(scenes[4].to_dict())
    a, b = street_layout.street_mesh(again.street), street_layout.street_mesh(scenes[4].street)
    assert sorted(a) == sorted(b)
    assert all(np.array_equal(a[k][0], b[k][0]) and np.array_equal(a[k][1], b[k][1]) for k in a)
    assert json_bytes(scenes[5].to_dict()) != json_bytes(scenes[4].to_dict())


# --------------------------------------------------------------------------- surfaces
def test_every_person_stands_on_a_sidewalk_or_a_crosswalk(scenes):
    counts = {"crosswalk": 0, "sidewalk": 0}
    for scene in scenes:
        street = scene.street
        for o in scene.objects:
            if o.cls != "person" or o.rides is not None:
                continue
            x, y, z = o.pose.position_m
            on_crosswalk = y == 0.0 and any(inside(r, x, z) for r in crosswalk_rects(street))
            on_sidewalk = y == street.curb_height_m and any(
                inside(r, x, z) for r in sidewalk_rects(street))
            assert on_crosswalk or on_sidewalk, (scene.seed, o.pose, street.layout)
            counts["crosswalk"] += on_crosswalk
            counts["sidewalk"] += on_sidewalk
    assert counts["crosswalk"] >= 3 and counts["sidewalk"] >= 10, counts


def test_cars_on_the_road_and_parked_rows_in_their_bays(scenes):
    rows, parked = 0, 0
    for scene in scenes:
        hw = scene.street.road_width_m / 2
        cars = [o for o in scene.objects if o.cls == "car"]
        for car in cars:
            x, y, z = car.pose.position_m
            assert y == 0.0 and abs(x) + car.params["width_m"] / 2 <= hw + 1e-9, car.pose
        for row in scene.street.layout["parking_rows"]:
            rows += 1
            zs = row["boundaries_z_m"]
            bay_centres = [(a + b) / 2 for a, b in zip(zs[:-1], zs[1:])]
            for c in cars:
                x, _, z = c.pose.position_m
                if min(zs) <= z <= max(zs) and x * row["side"] > hw - row["width_m"]:
                    assert min(abs(z - m) for m in bay_centres) <= 0.25 + 1e-9, (z, zs)
                    assert c.velocity_m_s == (0.0, 0.0, 0.0)
                    parked += 1
    assert rows >= 5 and parked >= rows, (rows, parked)


def test_bicycles_on_lanes_racks_or_sidewalks_clear_of_the_hoops(scenes):
    at_racks = 0
    for scene in scenes:
        street = scene.street
        racks = [o for o in scene.objects if o.asset == "furniture"
                 and o.params["kind"] == "bike_rack"]
        for bike in (o for o in scene.objects if o.cls == "bicycle"):
            x, y, z = bike.pose.position_m
            if bike.moving:
                assert y == 0.0 and abs(x) < street.road_width_m / 2
                continue
            assert y == street.curb_height_m
            assert any(inside(r, x, z) for r in sidewalk_rects(street))
            box = mesh_aabb(bike)
            for rack in racks:
                if abs(rack.pose.position_m[0] - x) > 1e-9:
                    continue
                at_racks += 1
                for hoop_z in rack_hoop_z_m(rack.params):
                    z_hoop = rack.pose.position_m[2] + hoop_z
                    r = rack.params["tube_radius_m"]
                    assert not box[0, 2] - r < z_hoop < box[1, 2] + r, (box, z_hoop)
                side = np.sign(x)
                assert min(abs(box[:, 0])) >= street.road_width_m / 2 - 1e-6 and \
                    max(abs(box[:, 0])) <= street.road_width_m / 2 + street.sidewalk_width_m, side
    assert at_racks >= 3


def test_furniture_stands_clear_of_labelled_objects(scenes):
    for scene in scenes:
        targets = [(o, mesh_aabb(o)) for o in scene.targets()]
        for f in (o for o in scene.objects if o.asset == "furniture"):
            if f.params["kind"] == "bike_rack":
                continue  # its bicycles stand between its hoops (the test above)
            fb = mesh_aabb(f)
            for o, ob in targets:
                overlap = (fb[0, [0, 2]] < ob[1, [0, 2]]) & (ob[0, [0, 2]] < fb[1, [0, 2]])
                assert not overlap.all(), (scene.seed, f.params["kind"], o.cls, fb, ob)


def test_clutter_is_never_labelled_and_lights_stand_at_the_corners(scenes):
    intersections = 0
    for scene in scenes:
        furniture = [o for o in scene.objects if o.asset == "furniture"]
        assert furniture and all(o.cls is None for o in furniture)
        assert {o.cls for o in scene.targets()} <= {"car", "person", "bicycle"}
        cross = scene.street.layout.get("cross_street")
        if cross is None:
            continue
        intersections += 1
        lights = [o for o in furniture if o.params["kind"] == "traffic_light"]
        near = [o for o in lights if abs(abs(o.pose.position_m[2] - cross["z_m"])
                                         - (cross["width_m"] / 2 + 4.2)) < 1e-9]
        assert len(near) == 4
    assert intersections >= 4


def test_street_mesh_is_cut_by_the_cross_street(scenes):
    scene = next(s for s in scenes if s.street.layout.get("cross_street"))
    street, cross = scene.street, scene.street.layout["cross_street"]
    parts = street_layout.street_mesh(street)
    for name in ("sidewalk", "curb"):
        v = parts[name][0]
        across = np.abs(v[:, 0]) <= street.road_width_m / 2 + street.sidewalk_width_m + 1e-6
        inside_band = np.abs(v[:, 2] - cross["z_m"]) < cross["width_m"] / 2 - 1e-6
        assert not (across & inside_band).any(), name
    v, f = parts["asphalt"]
    top = v[f].mean(axis=1)  # triangle centroids of the flat asphalt
    assert (np.abs(top[:, 2] - cross["z_m"]) < cross["width_m"] / 2).any()
    assert (np.abs(top[:, 0]) > street.road_width_m / 2 + street.sidewalk_width_m).any()


def test_furniture_meshes_are_closed_and_face_outward():
    examples = {
        "traffic_light": {"height_m": 3.0, "radius_m": 0.06, "housing_size_m": [0.32, 0.95, 0.26]},
        "sign_pole": {"height_m": 2.8, "radius_m": 0.03, "sign_size_m": 0.6,
                      "shapes": ["triangle", "octagon"]},
        "bollards": {"count": 4, "spacing_m": 1.5, "height_m": 0.9, "radius_m": 0.1},
        "fence": {"length_m": 8.0, "height_m": 1.0, "post_spacing_m": 2.0, "balusters": True},
        "bike_rack": {"hoops": 3, "spacing_m": 0.95, "width_m": 0.7, "height_m": 0.8,
                      "tube_radius_m": 0.025},
    }
    assert set(examples) == set(FURNITURE_BUILDERS)
    for kind, params in examples.items():
        for part, (v, f) in FURNITURE_BUILDERS[kind](params).items():
            if part == "band":
                continue  # an open ring on the bollards
            assert assets.signed_volume(v, f) > 0, (kind, part)
            assert v[:, 1].min() >= -1e-9, (kind, part)


# --------------------------------------------------------------------------- renders
@pytest.fixture(scope="module")
def renderer():
    from synth.render.renderer import Renderer

    return Renderer(denoise=False)


def test_rendered_labels_hold_only_targets_and_clutter_has_its_own_ids(scenes, renderer):
    scene = next(s for s in scenes if s.street.layout.get("cross_street")
                 and s.camera.mode == "car_mounted")
    res = renderer.render(scene, width=96, height=64, spp=2, seed=1)
    target_ids = {o.id for o in scene.targets()}
    furniture_ids = {o.id for o in scene.objects if o.asset == "furniture"}
    assert res.labels and {lab["id"] for lab in res.labels} <= target_ids
    assert furniture_ids & set(np.unique(res.instances).tolist())
    for lab in res.labels:
        assert lab["visible_pixels"] == int((res.instances == lab["id"]).sum())


def test_a_context_scene_renders_the_same_bytes_twice(scenes, renderer):
    scene = next(s for s in scenes if s.street.layout.get("cross_street"))
    a = renderer.render(scene, width=96, height=64, spp=2, seed=3)
    b = renderer.render(Scene.from_dict(scene.to_dict()), width=96, height=64, spp=2, seed=3)
    assert a.radiance.tobytes() == b.radiance.tobytes()
    assert a.instances.tobytes() == b.instances.tobytes() and a.labels == b.labels


def test_a_fence_occludes_the_person_behind_it(renderer):
    rng = np.random.default_rng(0)
    camera = CameraSpec(focal_length_mm=35.0, position_m=(0.0, 1.2, 0.0),
                        look_at_m=(0.0, 1.0, 8.0), f_number=16.0, exposure_time_s=0.001)
    person = SceneObject(1, "person", "person", Pose((0.0, 0.0, 8.0), 180.0),
                         params=sample_person_shape(rng, 1.75, "standing"),
                         materials=person_materials(rng))
    fence = SceneObject(2, None, "furniture", Pose((0.0, 0.0, 5.0), 90.0),
                        params={"kind": "fence", "length_m": 3.0, "height_m": 1.1,
                                "post_spacing_m": 1.0, "balusters": True},
                        materials={"metal": Material("paint", (0.3, 0.3, 0.3))})
    base = Scene(objects=(person,), street=make_street(), lighting=make_daylight(),
                 camera=camera, seed=0)
    alone = renderer.render(base, width=96, height=64, spp=2, seed=0)
    behind = renderer.render(dataclasses.replace(base, objects=(person, fence)), width=96,
                             height=64, spp=2, seed=0)
    (a,), (b,) = alone.labels, behind.labels
    silhouette = alone.instances == 1
    assert b["visible_pixels"] < a["visible_pixels"]
    hidden = silhouette & (behind.instances != 1)
    assert hidden.any() and (behind.instances[hidden] == 2).all()  # hidden by the fence only
    assert b["occlusion"] > a["occlusion"]


# --------------------------------------------------------------------------- library
@pytest.fixture(scope="module")
def library():
    from synth.library.cache import library_dir, library_status
    from synth.library.manifest import load_manifest
    from synth.library.scenes import SceneLibrary

    manifest = load_manifest()
    if not library_status(library_dir(), manifest)["current"]:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but no current asset library in {library_dir()}")
        pytest.skip(f"no asset library in {library_dir()} (run `synth assets install`)")
    return SceneLibrary(manifest)


def test_library_meshes_placed_by_the_context_have_exact_boxes(library, renderer):
    """Library cars in parked rows and bicycles at racks, at their placed poses, each alone
    and still, seen from the road 5 m away (from the scene's camera they are mostly small,
    with sub-pixel parts): the mesh's projected silhouette box equals the instance-pixel
    box and the label box (1 px)."""
    cfg = validate_config({"assets": {"library_share": {"car": 1.0, "bicycle": 1.0}},
                           "context": {"bike_racks": [2, 2], "parked_rows": [2, 2]}})
    w, h, done = 96, 64, set()
    for seed in range(12):
        scene = sample_scene(cfg, np.random.default_rng(seed), seed=seed, library=library)
        racks_x = {o.pose.position_m[0] for o in scene.objects if o.asset == "furniture"
                   and o.params["kind"] == "bike_rack"}
        rows = scene.street.layout["parking_rows"]
        for o in scene.targets():
            at_rack = o.cls == "bicycle" and o.pose.position_m[0] in racks_x
            in_row = o.cls == "car" and any(min(r["boundaries_z_m"]) <= o.pose.position_m[2]
                                            <= max(r["boundaries_z_m"]) for r in rows)
            if o.asset != "library" or o.cls in done or not (at_rack or in_row):
                continue
            x, _, z = o.pose.position_m
            target = (x, 0.5 * o.params["height_m"], z)  # seen from the road, 5 m away
            camera = dataclasses.replace(scene.camera, position_m=(
                x - np.sign(x) * 5.0, 1.3, z - 2.0), look_at_m=target, focus_distance_m=5.4)
            alone = dataclasses.replace(scene, objects=(o,), camera=camera,
                                        lighting=dataclasses.replace(scene.lighting, spots=()))
            v = np.concatenate([m[0] for m in assets.object_mesh(o).values()])
            uv, depth = alone.camera.project(v, w, h)
            box = [uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()]
            if (depth <= 0).any() or box[0] < 1 or box[1] < 1 or box[2] > w - 1 \
                    or box[3] > h - 1 or (box[2] - box[0]) * (box[3] - box[1]) < 150:
                continue  # truncated or tiny (sub-pixel parts): not a clean comparison
            res = renderer.render(alone, width=w, height=h, spp=2, seed=seed)
            (label,) = res.labels
            ys, xs = np.nonzero(res.instances == o.id)
            pixels = [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]
            assert np.abs(np.subtract(pixels, box)).max() <= 1.0, (o.params, pixels, box)
            assert np.abs(np.subtract(label["box"], box)).max() <= 1.0, (label, box)
            done.add(o.cls)
        if done == {"car", "bicycle"}:
            break
    assert done == {"car", "bicycle"}, done
