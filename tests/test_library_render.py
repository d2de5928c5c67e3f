"""Library assets in a scene, through the Mitsuba path: exact labels and same bytes.
Needs the installed asset library (skipped without it, except under CI=true)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from synth.render import assets
from synth.library.cache import library_dir, library_status
from synth.library.manifest import load_manifest
from synth.library.objects import library_materials
from synth.scene import CameraSpec, Pose, Scene, SceneObject, make_daylight, make_street

W, H = 64, 48


@pytest.fixture(scope="module")
def manifest():
    m = load_manifest()
    if not library_status(library_dir(), m)["current"]:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but no current asset library in {library_dir()}")
        pytest.skip(f"no asset library in {library_dir()} (run `synth assets install`)")
    return m


def library_object(manifest, oid, asset_id, position, yaw, seed):
    spec = manifest.asset(asset_id)
    return SceneObject(oid, spec.cls, "library", Pose(position, yaw), params={"asset_id": asset_id},
                       materials=library_materials(spec, np.random.default_rng(seed)))


def test_library_car_and_person_render_with_exact_boxes_and_same_bytes(manifest):
    from synth.render.renderer import Renderer

    cam = CameraSpec(focal_length_mm=30.0, f_number=8.0, focus_distance_m=10.0,
                     position_m=(0.0, 1.4, 0.0), look_at_m=(0.8, 1.0, 10.0))
    car = library_object(manifest, 1, "sh3d/scopia/suv", (0.0, 0.0, 11.0), 30.0, 1)
    person = library_object(manifest, 2, "sh3d/reallusion/male01", (2.8, 0.0, 8.0), -90.0, 2)
    scene = Scene((car, person), make_street(), make_daylight(), cam, seed=0)
    renderer = Renderer(denoise=False)
    res = renderer.render(scene, width=W, height=H, spp=4, seed=0)
    labels = {lab["id"]: lab for lab in res.labels}
    assert set(labels) == {1, 2} and labels[1]["class"] == "car" and labels[2]["class"] == "person"
    v = np.concatenate([m[0] for m in assets.object_mesh(car).values()])
    uv, depth = cam.project(v, W, H)
    assert (depth > 0).all()
    expect = [uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()]
    assert np.abs(np.asarray(labels[1]["box"]) - np.asarray(expect)).max() <= 1.0, \
        (labels[1]["box"], expect)
    assert labels[1]["visible_pixels"] == int((res.instances == 1).sum()) > 100
    # Same seed, same bytes after another scene was rendered in between.
    other = Scene((car,), make_street(), make_daylight(), cam, seed=0)
    renderer.render(other, width=W, height=H, spp=4, seed=3)
    again = renderer.render(scene, width=W, height=H, spp=4, seed=0)
    assert again.radiance.tobytes() == res.radiance.tobytes()
    assert np.array_equal(again.instances, res.instances)
