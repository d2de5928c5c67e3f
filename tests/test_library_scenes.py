"""Library objects in sampled scenes (issue 22): the config mix, placement, exact labels,
CREDITS, the refusal without a library, and v1's scenes unchanged.

Tests that need the installed asset library skip without it (fail under CI=true)."""

from __future__ import annotations

import dataclasses
import hashlib
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rawsight_format.jsonio import json_bytes, read_json
from synth.errors import InputError
from synth.library.cache import library_dir, library_status
from synth.library.manifest import load_manifest
from synth.library.scenes import SceneLibrary, scene_library
from synth.render import assets
from synth.scene import Scene, load_scene_config, sample_scene, validate_config
from synth.scene.config import LIBRARY_SLOTS, library_requested

ROOT = Path(__file__).resolve().parents[1]
W, H = 64, 48
#: Every slot from the library (the test wants library objects of every kind).
ALL_LIBRARY = {"assets": {"library_share": {s: 1.0 for s in LIBRARY_SLOTS}, "vehicles": [1, 2]},
               "objects": {"bicycle": {"count": [2, 3], "ridden_fraction": 0.3}}}
#: sha256 of datasets/bench.yaml's scenes of seeds 0-3 (json_bytes of Scene.to_dict),
#: computed with the code before the asset library. The scenes only: the config's render
#: settings changed with issue 24's cuts (a new build of the same scenes).
BENCH_V1_SCENES_SHA256 = "9d8c4d70a0e1f15e0ea4879068e763379b80f2ac467e110f1259883c578da827"


@pytest.fixture(scope="module")
def manifest():
    return load_manifest()


@pytest.fixture(scope="module")
def library(manifest):
    if not library_status(library_dir(), manifest)["current"]:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but no current asset library in {library_dir()}")
        pytest.skip(f"no asset library in {library_dir()} (run `synth assets install`)")
    return SceneLibrary(manifest)


# --------------------------------------------------------------------------- config, v1
def test_assets_section_is_optional_and_validated():
    assert "assets" not in validate_config({})
    assert "assets" not in load_scene_config(ROOT / "datasets" / "bench.yaml")
    assert "assets" not in load_scene_config()  # scenes/street.yaml: procedural by default
    mixed = load_scene_config(ROOT / "scenes" / "street-library.yaml")
    assert library_requested(mixed) and mixed["assets"] == validate_config({"assets": {}})["assets"]
    assert mixed["assets"]["library_share"]["car"] == 0.7
    with pytest.raises(InputError, match=r"assets.library_share.car = 1.5 .*\[0, 1\]"):
        validate_config({"assets": {"library_share": {"car": 1.5}}}, "x.yaml")
    with pytest.raises(InputError, match=r"unknown key assets.library_share.truck"):
        validate_config({"assets": {"library_share": {"truck": 0.5}}}, "x.yaml")
    with pytest.raises(InputError, match=r"assets.vehicles"):
        validate_config({"assets": {"vehicles": [3, 1]}}, "x.yaml")


def test_bench_v1_scenes_are_unchanged():
    cfg = load_scene_config(ROOT / "datasets" / "bench.yaml")
    digest = hashlib.sha256()
    for seed in range(4):
        digest.update(json_bytes(sample_scene(cfg, np.random.default_rng(seed), seed=seed).to_dict()))
    assert digest.hexdigest() == BENCH_V1_SCENES_SHA256


def test_zero_shares_draw_nothing_more(manifest):
    """An assets section asking for nothing gives the procedural scenes exactly."""
    zero = validate_config({"assets": {"library_share": {s: 0.0 for s in LIBRARY_SLOTS},
                                       "vehicles": 0}})
    assert not library_requested(zero) and scene_library(zero, "zero.yaml") is None
    for seed in range(3):
        a = sample_scene(validate_config({}), np.random.default_rng(seed), seed=seed)
        b = sample_scene(zero, np.random.default_rng(seed), seed=seed,
                         library=SceneLibrary(manifest))
        assert a == b


def test_library_config_without_library_object_is_refused():
    with pytest.raises(InputError, match="asks for library objects"):
        sample_scene(validate_config({"assets": {}}), np.random.default_rng(0), seed=0)


# --------------------------------------------------------------------------- default
def test_without_config_the_library_config_is_the_default_when_installed(
        tmp_path, monkeypatch, capsys):
    """No library: ``synth generate`` uses scenes/street.yaml (procedural) and says so in one
    line, and the manifest names it; an installed library makes scenes/street-library.yaml
    the default (``synth doctor`` says which)."""
    from synth.commands.doctor import default_scenes_line
    from synth.commands.generate import config_from_args
    from synth.dataset.item import build_job
    from synth.library.scenes import LIBRARY_CONFIG_PATH, default_scene_config

    monkeypatch.chdir(ROOT)
    empty = tmp_path / "no-library"
    empty.mkdir()
    monkeypatch.setenv("RAWSIGHT_ASSETS_DIR", str(empty))
    assert default_scene_config() == (ROOT / "scenes" / "street.yaml", False)
    assert "scenes/street.yaml" in default_scenes_line() and "procedural" in default_scenes_line()
    path = config_from_args(SimpleNamespace(config=None))  # what generate / sweep / render do
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scenes/street.yaml, procedural" in err[0], err
    recorded = build_job(config_path=path, width=32, height=24, spp=1).config()
    assert recorded["scene_config_file"] == "scenes/street.yaml"
    assert "assets" not in recorded["scene_config"]
    monkeypatch.undo()  # the real library folder (and working folder) again
    if not library_status(library_dir(), load_manifest())["current"]:
        pytest.skip(f"no asset library in {library_dir()}: the library default is not checked")
    assert default_scene_config() == (LIBRARY_CONFIG_PATH, True)
    assert default_scenes_line().startswith("scenes/street-library.yaml")


# --------------------------------------------------------------------------- refusal
def test_library_config_refused_without_the_library_before_anything_is_written(
        tmp_path, monkeypatch, capsys):
    from synth.cli import main
    from synth.dataset.item import build_job

    empty = tmp_path / "no-library"
    empty.mkdir()
    monkeypatch.setenv("RAWSIGHT_ASSETS_DIR", str(empty))
    config = ROOT / "scenes" / "street-library.yaml"
    with pytest.raises(InputError, match=r"street-library.yaml asks for library objects .*no asset "
                                         r"library; run 'synth assets install'"):
        build_job(config_path=config, width=W, height=H, spp=2)
    for cmd in (["generate", "--n", "1"], ["render", "--seed", "0"]):
        out = tmp_path / cmd[0]
        code = main([*cmd, "--config", str(config), "--out", str(out), "--width", "64",
                     "--height", "48", "--spp", "2"])
        err = capsys.readouterr().err
        assert code != 0 and "synth assets install" in err and "street-library.yaml" in err
        assert len(err.strip().splitlines()) == 1 and not out.exists(), err
    # A procedural config is not refused (and never looks at the library).
    assert build_job(config_path=ROOT / "datasets" / "bench.yaml", sensor=str(
        ROOT / "datasets" / "bench-camera.yaml"), width=W, height=H, spp=2).library is None


# --------------------------------------------------------------------------- sampling
def sampled(library, seed: int, extra: dict | None = None) -> Scene:
    cfg = validate_config({**ALL_LIBRARY, **(extra or {})})
    return sample_scene(cfg, np.random.default_rng(seed), seed=seed, library=library)


def test_library_scene_is_deterministic_and_mixes_every_slot(library):
    scenes = [sampled(library, seed) for seed in range(4)]
    assert [sampled(library, seed) for seed in range(4)] == scenes
    assert Scene.from_dict(scenes[0].to_dict()) == scenes[0]
    used = {library.manifest.asset(o.params["asset_id"]).cls
            for s in scenes for o in s.objects if o.asset == "library"}
    assert {"car", "person", "bicycle"} <= used
    assert used & {"truck", "bus", "motorbike"} and used & {"tree", "hedge"}
    assert used & {"bench", "bin", "hydrant", "mailbox", "railing", "fence", "planter",
                   "rock", "cone"}
    for s in scenes:  # riders stay procedural, and ride procedural bicycles
        for rider in (o for o in s.objects if o.rides is not None):
            assert rider.asset == "person" and s.object(rider.rides).asset == "bicycle"
        ids = s.summary()["library_assets"]
        assert ids == sorted({o.params["asset_id"] for o in s.objects if o.asset == "library"})
    assert sampled(library, 1) != sampled(library, 2)


def test_library_objects_stand_on_the_ground_at_their_size_where_they_belong(library):
    checked = 0
    for seed in range(4):
        scene = sampled(library, seed)
        half_road = scene.street.road_width_m / 2
        curb = scene.street.curb_height_m
        for o in (o for o in scene.objects if o.asset == "library"):
            spec = library.manifest.asset(o.params["asset_id"])
            x, y, _ = o.pose.position_m
            v = np.concatenate([m[0] for m in assets.object_mesh(o).values()])
            ground = curb if abs(x) > half_road else 0.0
            assert y == ground and abs(v[:, 1].min() - ground) < 1e-5, (o.id, spec.id)
            local = np.concatenate([m[0] for m in assets.BUILDERS["library"](o.params).values()])
            extent = local.max(axis=0) - local.min(axis=0)
            assert np.allclose(extent, spec.size_m, rtol=2e-3), (spec.id, extent, spec.size_m)
            assert (o.params["width_m"], o.params["height_m"], o.params["length_m"]) == spec.size_m
            if spec.cls in ("car", "truck", "bus", "motorbike"):  # lanes and parking bays
                assert abs(x) + spec.size_m[0] / 2 < half_road + 0.05, (spec.id, x)
            elif spec.cls == "bicycle":  # parked on a sidewalk
                assert half_road < abs(x) < half_road + scene.street.sidewalk_width_m
            elif spec.cls == "person":  # sidewalk or crossing the road
                assert abs(x) < half_road + scene.street.sidewalk_width_m
            else:  # street props and vegetation: sidewalks
                assert abs(x) > half_road, (spec.id, x)
            checked += 1
    assert checked >= 20


# --------------------------------------------------------------------------- labels
def test_labels_exact_on_sampled_library_meshes(library):
    """Each library target alone, still: the label box, the instance-pixel box and the
    mesh's projected silhouette agree (to 1 px; the labels' rule)."""
    from synth.render.renderer import Renderer

    renderer = Renderer(denoise=False)
    done = set()
    for seed in range(6):
        scene = sampled(library, seed)
        for o in scene.objects:
            if o.asset != "library" or o.cls is None or o.cls in done:
                continue
            alone = dataclasses.replace(scene, objects=(dataclasses.replace(
                o, velocity_m_s=(0.0, 0.0, 0.0)),), lighting=dataclasses.replace(
                scene.lighting, spots=()))
            v = np.concatenate([m[0] for m in assets.object_mesh(o).values()])
            uv, depth = alone.camera.project(v, W, H)
            box = [uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()]
            if (depth <= 0).any() or box[0] < 1 or box[1] < 1 or box[2] > W - 1 \
                    or box[3] > H - 1 or (box[2] - box[0]) * (box[3] - box[1]) < 30:
                continue  # truncated or tiny: not a clean comparison
            res = renderer.render(alone, width=W, height=H, spp=2, seed=seed)
            (label,) = res.labels
            ys, xs = np.nonzero(res.instances == o.id)
            pixels = [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]
            assert np.abs(np.subtract(label["box"], box)).max() <= 1.0, (o.params, label, box)
            assert np.abs(np.subtract(pixels, box)).max() <= 1.0, (o.params, pixels, box)
            assert label["visible_pixels"] == len(xs)
            done.add(o.cls)
        if done == {"car", "person", "bicycle"}:
            break
    assert done == {"car", "person", "bicycle"}, done


# --------------------------------------------------------------------------- datasets
class LabelEveryTarget:
    """A stand-in renderer (the RenderBackend contract): flat radiance, one 4 x 4 label per
    target object, so the dataset's records of every object can be checked."""

    def render(self, scene, *, width, height, spp, seed):
        inst = np.zeros((height, width), np.uint16)
        labels = []
        for k, o in enumerate(scene.targets()):
            x0, y0 = (4 * k) % (width - 4), 4 * ((4 * k) // (width - 4)) % (height - 4)
            inst[y0:y0 + 4, x0:x0 + 4] = o.id
            labels.append({"id": o.id, "class": o.cls, "box": [x0, y0, x0 + 4, y0 + 4],
                           "visible_pixels": 16, "truncated": False, "occlusion": 0.0,
                           "difficult": False})
        radiance = np.full((height, width, 3), 0.01, np.float32)
        return SimpleNamespace(radiance=radiance, instances=inst, labels=labels,
                               stats={"variant": "stand-in"})


def test_dataset_records_asset_ids_and_credits_exactly_the_assets_used(library, tmp_path):
    from rawsight_format.folder import DatasetFolder
    from synth.dataset.generate import generate_dataset
    from synth.dataset.item import build_job, sample_item_scene

    config = tmp_path / "mix.yaml"
    config.write_text(json_bytes(ALL_LIBRARY).decode())  # JSON is YAML
    job = build_job(config_path=config, width=W, height=H, spp=2, seed=3)
    assert job.library is not None and "library" not in job.config()
    generate_dataset(job, tmp_path / "d", 3, renderer=LabelEveryTarget(), progress=False)
    folder = DatasetFolder(tmp_path / "d")
    used = set()
    for i in range(3):
        _, scene = sample_item_scene(job, i)
        meta = folder.read_meta(f"{i:06d}")
        library_ids = {o.id: o.params["asset_id"] for o in scene.objects if o.asset == "library"}
        assert meta["scene"]["library_assets"] == sorted(set(library_ids.values()))
        for rec in meta["objects"]:
            assert rec.get("asset_id") == library_ids.get(rec["id"]), rec
        assert any("asset_id" in rec for rec in meta["objects"])
        used |= set(library_ids.values())
    text = (tmp_path / "d" / "CREDITS.md").read_text()
    listed = {line.split("`")[1] for line in text.splitlines() if line.startswith("- `")}
    assert listed == used and len(used) >= 5
    for asset_id in used:
        spec = library.manifest.asset(asset_id)
        assert f"- `{asset_id}`: {spec.attribution}" in text
    assert read_json(tmp_path / "d" / "manifest.json", "manifest")["count"] == 3


def test_procedural_dataset_has_no_credits_and_no_asset_ids(tmp_path):
    from synth.dataset.generate import generate_dataset
    from synth.dataset.item import build_job

    job = build_job(config_path=ROOT / "datasets" / "bench.yaml", sensor=str(
        ROOT / "datasets" / "bench-camera.yaml"), width=W, height=H, spp=2)
    generate_dataset(job, tmp_path / "p", 2, renderer=LabelEveryTarget(), progress=False)
    assert not (tmp_path / "p" / "CREDITS.md").exists()
    meta = read_json(tmp_path / "p" / "meta" / "000000.json", "meta")
    assert "library_assets" not in meta["scene"]
    assert all("asset_id" not in o for o in meta["objects"])
