"""Mitsuba backend: projection, physics (units, linearity, depth of field, motion blur),
labels, determinism and the ``synth render`` command. Tiny renders (<= 96 px, <= 16 spp),
one shared renderer; checks compare two computations instead of golden pixels."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from synth.cli import main
from synth.render import assets
from synth.render.renderer import Renderer, read_exr, write_render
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
)
from synth.units import luminance_cd_m2

W, H = 64, 48


@pytest.fixture(scope="module")
def renderer():
    return Renderer(denoise=False)


def box_object(oid, position, size, color=(0.5, 0.5, 0.5), yaw=0.0, velocity=(0.0, 0.0, 0.0),
               cls="car", kind="matte"):
    return SceneObject(oid, cls, "box", Pose(tuple(position), yaw), tuple(velocity),
                       params={"size_m": list(size), "shape": "box"},
                       materials={"surface": Material(kind, tuple(color))})


def scene_of(objects, camera, lighting=None):
    return Scene(objects=tuple(objects), street=make_street(), lighting=lighting or make_daylight(),
                 camera=camera, seed=0)


def edge_width(profile: np.ndarray) -> float:
    """Width (px) of the 10 %-90 % transition of a monotone-ish step profile."""
    lo, hi = float(profile.min()), float(profile.max())
    p = (profile - lo) / max(hi - lo, 1e-12)
    if p[0] > p[-1]:
        p = p[::-1]
    first = int(np.argmax(p > 0.1))
    last = int(np.argmax(p > 0.9))
    return float(last - first)


def test_box_label_is_the_pinhole_projection(renderer):
    cam = CameraSpec(focal_length_mm=35.0, f_number=8.0, focus_distance_m=12.0,
                     position_m=(0.0, 1.4, 0.0), look_at_m=(0.6, 1.0, 10.0))
    obj = box_object(1, (1.2, 0.0, 12.0), (1.6, 1.5, 2.4), yaw=25.0)
    scene = scene_of([obj], cam)
    res = renderer.render(scene, width=W, height=H, spp=1, seed=0)
    (lab,) = res.labels
    v = np.concatenate([m[0] for m in assets.object_mesh(obj).values()])
    uv, depth = cam.project(v, W, H)
    assert (depth > 0).all()
    expect = [uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()]
    assert np.abs(np.asarray(lab["box"]) - np.asarray(expect)).max() <= 1.0, (lab["box"], expect)
    assert lab["occlusion"] < 0.02 and not lab["truncated"] and lab["class"] == "car"
    assert lab["visible_pixels"] == int((res.instances == 1).sum()) > 50


def test_white_patch_luminance_is_illuminance_over_pi_and_linear(renderer):
    """A horizontal Lambertian patch under sun + sky: L = rho E / pi (units), and the sun's
    share scales linearly with its irradiance."""
    cam = CameraSpec(focal_length_mm=50.0, f_number=16.0, focus_distance_m=3.0,
                     position_m=(0.0, 3.0, 0.0), look_at_m=(0.0, 0.0, 0.3))
    rho = 0.8
    patch = box_object(1, (0.0, 0.0, 0.3), (4.0, 0.02, 4.0), color=(rho, rho, rho))
    day = make_daylight(55.0, 40.0)

    def patch_luminance(lighting):
        res = renderer.render(scene_of([patch], cam, lighting), width=32, height=24, spp=16, seed=1)
        assert (res.instances == 1).all()
        return float(luminance_cd_m2(res.radiance.reshape(-1, 3).astype(np.float64)).mean())

    both = patch_luminance(day)
    assert both == pytest.approx(rho * day.illuminance_lux / math.pi, rel=0.03)
    sky_only = patch_luminance(day.scaled(sun=0.0))
    double = patch_luminance(day.scaled(sun=2.0))
    assert double - sky_only == pytest.approx(2.0 * (both - sky_only), rel=0.02)


def test_wide_aperture_blurs_an_out_of_focus_edge(renderer):
    def row(f_number):
        cam = CameraSpec(focal_length_mm=50.0, f_number=f_number, focus_distance_m=1.0,
                         position_m=(0.0, 1.5, 0.0), look_at_m=(0.0, 1.5, 10.0))
        dark = box_object(1, (-1.0, 0.0, 10.0), (2.0, 4.0, 0.2), color=(0.02, 0.02, 0.02))
        res = renderer.render(scene_of([dark], cam), width=W, height=H, spp=16, seed=2)
        rows = res.radiance[H // 4 - 2:H // 4 + 2, W // 2 - 12:W // 2 + 12]  # dark box | sky
        return luminance_cd_m2(rows.astype(np.float64)).mean(axis=0)

    sharp, soft = edge_width(row(16.0)), edge_width(row(1.4))
    assert sharp <= 2.0
    assert soft >= sharp + 2.0  # thin lens: CoC ~ 4.7 px here at f/1.4


def test_motion_blur_smears_along_the_velocity_only(renderer):
    cam = CameraSpec(focal_length_mm=50.0, f_number=32.0, focus_distance_m=10.0,
                     exposure_time_s=0.05, position_m=(0.0, 1.5, 0.0), look_at_m=(0.0, 1.5, 10.0))
    moving = box_object(1, (1.2, 1.0, 10.0), (0.8, 0.8, 0.2), color=(0.9, 0.9, 0.9),
                        velocity=(-10.0, 0.0, 0.0))  # 0.5 m across the view in 1/20 s
    static = box_object(2, (-1.2, 1.0, 10.0), (0.8, 0.8, 0.2), color=(0.9, 0.9, 0.9))
    scene = scene_of([moving, static], cam, make_daylight(50.0, 180.0))
    sub, _, blur = renderer.plan(scene, W, H, 16)
    assert blur == pytest.approx(0.5 * 50.0 / 23.2 * W / 10.0, rel=0.05) and sub > 1
    res = renderer.render(scene, width=W, height=H, spp=16, seed=3)
    assert res.stats["subframes"] == sub and res.stats["spp"] == 16
    y = luminance_cd_m2(res.radiance.astype(np.float64))
    box_m = res.labels[0]["box"] if res.labels[0]["id"] == 1 else res.labels[1]["box"]
    box_s = res.labels[1]["box"] if res.labels[0]["id"] == 1 else res.labels[0]["box"]
    ym, ys = (box_m[1] + box_m[3]) // 2, (box_s[1] + box_s[3]) // 2
    xm, xs = (box_m[0] + box_m[2]) // 2, (box_s[0] + box_s[2]) // 2
    horiz_m = edge_width(y[ym, box_m[2] - 8:box_m[2] + 8])
    horiz_s = edge_width(y[ys, box_s[2] - 8:box_s[2] + 8])
    vert_m = edge_width(y[box_m[1] - 5:box_m[1] + 5, xm])
    vert_s = edge_width(y[box_s[1] - 5:box_s[1] + 5, xs])
    assert horiz_s <= 2.0 and vert_s <= 2.0  # static: sharp both ways
    assert horiz_m >= horiz_s + 3.0  # moving: smeared along x (~6.9 px)
    assert vert_m <= 2.0  # ... but not across its velocity


@pytest.fixture(scope="module")
def default_renders(renderer):
    cfg = load_scene_config()
    out = []
    for seed in (1, 2, 4):
        scene = sample_scene(cfg, np.random.default_rng(seed), seed=seed)
        out.append((scene, renderer.render(scene, width=W, height=H, spp=2, seed=seed)))
    return out


def test_labels_cover_exactly_their_instance_pixels(default_renders):
    seen = 0
    for scene, res in default_renders:
        ids = res.instances
        assert ids.dtype == np.uint16 and ids.shape == (H, W)
        valid = {0} | {o.id for o in scene.objects}
        assert set(np.unique(ids).tolist()) <= valid
        for lab in res.labels:
            x1, y1, x2, y2 = lab["box"]
            assert 0 <= x1 < x2 <= W and 0 <= y1 < y2 <= H
            mask = ids == lab["id"]
            assert mask[y1:y2, x1:x2].sum() == mask.sum() == lab["visible_pixels"]
            # tight: every edge row / column of the box holds the instance
            assert mask[y1, x1:x2].any() and mask[y2 - 1, x1:x2].any()
            assert mask[y1:y2, x1].any() and mask[y1:y2, x2 - 1].any()
            assert 0.0 <= lab["occlusion"] <= 1.0
            assert lab["class"] == scene.object(lab["id"]).cls
            if lab["visible_pixels"] < 0.001 * W * H:  # scenes/street.yaml's default
                assert lab["difficult"]
            seen += 1
        labelled = {lab["id"] for lab in res.labels}
        for o in scene.targets():  # unlabelled targets are (nearly) invisible
            if o.id not in labelled:
                assert (ids == o.id).sum() < max(4, 0.0002 * W * H)
    assert seen > 0


def test_difficult_and_dropped_do_not_depend_on_the_resolution(default_renders):
    """The same instance image at twice the resolution (each pixel 2 x 2) keeps the same
    labels and the same difficult flags: the thresholds are fractions of the frame (only the
    4-pixel floor of labels.MIN_LABEL_PIXELS is absolute)."""
    from synth.render.labels import compute_labels

    compared = 0
    for scene, res in default_renders:
        big = np.kron(res.instances, np.ones((2, 2), dtype=res.instances.dtype))
        small = {lab["id"]: lab for lab in compute_labels(res.instances, scene)}
        large = {lab["id"]: lab for lab in compute_labels(big, scene)}
        # equal sets, but for objects under the 4-pixel floor at the small size
        assert set(small) == {i for i, lab in large.items() if lab["visible_pixels"] >= 16}
        for oid, lab in small.items():
            assert large[oid]["visible_pixels"] == 4 * lab["visible_pixels"]
            if abs(large[oid]["occlusion"] - 0.85) > 0.05:  # not at the occlusion threshold
                assert large[oid]["difficult"] == lab["difficult"]
            compared += 1
    assert compared > 0


def test_noise_floor_is_measured_and_recorded(default_renders, tmp_path):
    scene, res = default_renders[0]
    nf = res.stats["noise_floor"]
    assert nf["spp"] == 2 and 0.0 < nf["raw"]["median_rel_error"] < 1.0
    paths = write_render(res, scene, tmp_path)
    doc = json.loads(paths["scene.json"].read_text())
    assert doc["render"]["noise_floor"]["raw"] == nf["raw"]
    assert Scene.from_dict(doc) == scene


def test_same_seed_same_bytes_and_reuse(renderer, tmp_path):
    r = renderer
    r.denoise = True  # the denoiser is deterministic too
    calls = r.render_calls
    cfg = load_scene_config()
    scene = sample_scene(cfg, np.random.default_rng(5), seed=5)
    a = write_render(r.render(scene, width=W, height=H, spp=4, seed=5), scene, tmp_path / "a")
    other = sample_scene(cfg, np.random.default_rng(6), seed=6)
    assert other != scene
    r.render(other, width=W, height=H, spp=4, seed=6)  # the renderer's state moves on
    res_b = r.render(scene, width=W, height=H, spp=4, seed=5)
    b = write_render(res_b, scene, tmp_path / "b")
    for name in ("radiance.exr", "instances.png", "labels.json", "preview.png"):
        assert a[name].read_bytes() == b[name].read_bytes(), name
    assert r.render_calls == calls + 3
    # Same scene again with new camera settings: the loaded scene is reused.
    again = r.render(scene.with_camera(f_number=11.0), width=W, height=H, spp=4, seed=5)
    assert again.stats["reused_scene"] and r.render_calls == calls + 4
    c = r.render(scene, width=W, height=H, spp=4, seed=7)
    assert not np.array_equal(c.radiance, res_b.radiance)  # another render seed
    r.denoise = False


def test_exr_holds_float32_radiance(default_renders, tmp_path):
    scene, res = default_renders[1]
    paths = write_render(res, scene, tmp_path)
    back = read_exr(paths["radiance.exr"])
    assert back.dtype == np.float32 and np.array_equal(back, res.radiance)
    png = Image.open(paths["instances.png"])
    assert png.mode in ("I;16", "I") and np.array_equal(np.asarray(png).astype(np.uint16), res.instances)
    assert Image.open(paths["preview.png"]).size == (W, H)
    assert not list(tmp_path.glob(".*tmp*"))  # no temporary files left behind


def test_cli_renders_one_scene(tmp_path, capsys):
    out = tmp_path / "render"
    rc = main(["render", "--seed", "3", "--out", str(out), "--width", str(W), "--height", str(H),
               "--config", str(Path(__file__).resolve().parents[1] / "scenes" / "street.yaml"),
               "--spp", "2"])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "preview:" in printed and str(out / "preview.png") in printed
    names = sorted(p.name for p in out.iterdir())
    assert names == ["instances.png", "labels.json", "preview.png", "radiance.exr", "scene.json"]
    doc = json.loads((out / "scene.json").read_text())
    cfg = load_scene_config()
    assert Scene.from_dict(doc) == sample_scene(cfg, np.random.default_rng(3), seed=3)
    assert doc["render"]["spp"] == 2 and doc["render"]["width"] == W
    labels = json.loads((out / "labels.json").read_text())["labels"]
    assert all(set(lab) >= {"id", "class", "box", "visible_pixels", "truncated", "occlusion",
                            "difficult"} for lab in labels)


def test_cli_bad_config_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("camera:\n  f_number: [0.2, 4]\n")
    out = tmp_path / "never"
    rc = main(["render", "--seed", "1", "--out", str(out), "--config", str(bad)])
    err = capsys.readouterr().err
    assert rc == 2 and not out.exists()
    assert "camera.f_number" in err and "0.2" in err and "0.95" in err
    assert "Traceback" not in err
    rc = main(["render", "--seed", "1", "--out", str(out), "--spp", "0"])
    assert rc == 2 and not out.exists() and "--spp" in capsys.readouterr().err


def test_many_objects_keep_their_ids(renderer):
    cam = CameraSpec(focal_length_mm=20.0, f_number=8.0, position_m=(0.0, 12.0, -2.0),
                     look_at_m=(0.0, 0.0, 14.0))
    objs = [box_object(i + 1, (-6.0 + 1.5 * (i % 9), 0.0, 6.0 + 2.0 * (i // 9)), (0.8, 0.8, 0.8))
            for i in range(72)]
    res = renderer.render(scene_of(objs, cam), width=W, height=H, spp=1, seed=0)
    ids = set(np.unique(res.instances).tolist()) - {0}
    assert len(ids) > 60 and ids <= {o.id for o in objs}
    for lab in res.labels:
        uv, _ = cam.project(np.asarray(objs[lab["id"] - 1].pose.position_m)[None] + [0, 0.4, 0], W, H)
        x1, y1, x2, y2 = lab["box"]
        assert x1 - 1 <= uv[0, 0] <= x2 + 1 and y1 - 1 <= uv[0, 1] <= y2 + 1  # right id, right place


def test_render_rejects_impossible_settings(renderer):
    cfg = load_scene_config()
    scene = sample_scene(cfg, np.random.default_rng(0), seed=0)
    from synth.errors import InputError

    with pytest.raises(InputError, match="width"):
        renderer.render(scene, width=0, height=32, spp=1, seed=0)
    with pytest.raises(InputError, match="seed"):
        renderer.render(scene, width=32, height=32, spp=1, seed=-1)
    with pytest.raises(InputError, match=r"height = 2 is not allowed; allowed: an integer in \[4, "):
        renderer.render(scene, width=32, height=2, spp=1, seed=0)
    with pytest.raises(InputError, match=r"spp = 0 is not allowed; allowed: an integer in \[1, "):
        renderer.render(scene, width=32, height=32, spp=0, seed=0)
    with pytest.raises(InputError, match="width = True is not allowed"):
        renderer.render(scene, width=True, height=32, spp=1, seed=0)


def test_unknown_sampler_is_rejected_before_mitsuba_loads():
    from synth.errors import InputError

    with pytest.raises(InputError, match=r"sampler = 'sobol' is not allowed; allowed: one of "
                                         r"independent, multijitter"):
        Renderer(sampler="sobol")
