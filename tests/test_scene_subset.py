"""``synth generate --scenes`` and ``--scene-sensor`` (issue 21, lever 6): a dataset's own
scenes, a subset of them, captured by another sensor at the same field of view."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rawsight_format.manifest import read_id_list, read_manifest
from synth.cli import main
from synth.dataset.generate import generate_dataset
from synth.dataset.item import build_job, sample_item_scene
from synth.dataset.subset import scene_subset
from synth.errors import InputError
from test_generate import StandInRenderer, tree

ROOT = Path(__file__).resolve().parents[1]
BENCH = dict(config_path=ROOT / "datasets" / "bench.yaml", width=48, height=32, spp=2,
             captures_per_scene=2)
D3200 = str(ROOT / "datasets" / "bench-camera.yaml")
AR0132 = str(ROOT / "scenes" / "sensors" / "onsemi-ar0132at.yaml")


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """Ten scenes x 2 captures of the benchmark config (the stand-in renderer)."""
    out = tmp_path_factory.mktemp("subset") / "full"
    generate_dataset(build_job(sensor=D3200, **BENCH), out, 10, renderer=StandInRenderer(),
                     progress=False)
    return out


def test_a_split_subset_is_the_full_datasets_items_byte_for_byte(full, tmp_path):
    test_ids = read_id_list(full / "splits" / "test.txt")
    scenes = scene_subset("split:test", 10, 2, 0)
    assert scenes == sorted({int(i[:6]) for i in test_ids}) and len(scenes) == 2
    assert scene_subset(str(full / "splits" / "test.txt"), 10, 2, 0) == scenes
    out = tmp_path / "sub"
    rep = generate_dataset(build_job(sensor=D3200, **BENCH), out, 10, renderer=StandInRenderer(),
                           progress=False, scenes=scenes)
    assert rep["made"] == test_ids
    mine, theirs = tree(out), tree(full)
    for name, data in mine.items():  # every item file is the full dataset's
        if name.split("/")[0] in ("raw", "rgb", "masks", "annotations", "meta"):
            assert theirs[name] == data, name
    assert read_id_list(out / "splits" / "test.txt") == test_ids  # a test scene stays one
    assert read_id_list(out / "splits" / "train.txt") == []
    m = read_manifest(out)
    assert m["ids"] == test_ids and m["config"]["scene_subset"] == [f"{i:06d}" for i in scenes]
    again = generate_dataset(build_job(sensor=D3200, **BENCH), out, 10,
                             renderer=StandInRenderer(), progress=False, scenes=scenes)
    assert again["made"] == [] and again["kept"] == test_ids and tree(out) == mine  # resumes
    assert "scene_subset" not in read_manifest(full)["config"]


def test_the_other_sensor_sees_the_same_scenes_at_the_same_field_of_view():
    plain = build_job(sensor=D3200, **BENCH)
    other = build_job(sensor=AR0132, scene_sensor=D3200, **BENCH)
    assert plain.scene_config == other.scene_config  # what the scenes are sampled from
    assert "scene_camera" not in plain.config() and "scene_camera" in other.config()
    scale = 4.8 / plain.scene_config["camera"]["sensor_width_mm"]
    assert other.config()["scene_camera"]["focal_length_scale"] == pytest.approx(scale)
    for i in range(3):
        seed_a, a = sample_item_scene(plain, i)
        seed_b, b = sample_item_scene(other, i)
        assert seed_a == seed_b and a.objects == b.objects and a.lighting == b.lighting
        assert a.camera.position_m == b.camera.position_m and a.camera.look_at_m == b.camera.look_at_m
        assert b.camera.fov_x_deg == pytest.approx(a.camera.fov_x_deg, abs=1e-9)
        assert b.camera.focal_length_mm == pytest.approx(a.camera.focal_length_mm * scale)
        assert (b.camera.sensor_width_mm, b.camera.sensor_height_mm) == (4.8, 3.2)
    # without --scene-sensor the AR0132 samples scenes for its own 4.8 mm sensor: others
    own = build_job(sensor=AR0132, **BENCH)
    assert own.scene_config != plain.scene_config


def test_the_other_sensor_writes_its_own_levels_and_settings(tmp_path):
    out = tmp_path / "ar"
    job = build_job(sensor=AR0132, scene_sensor=D3200, **BENCH)
    generate_dataset(job, out, 10, renderer=StandInRenderer(), progress=False,
                     scenes=scene_subset("split:test", 10, 2, 0))
    for path in sorted((out / "meta").glob("*.json")):
        meta = json.loads(path.read_text())
        assert meta["sensor"]["name"] == "onsemi-ar0132at"
        assert meta["black_level"] == 168 * meta["raw_storage"]["dn_scale"]
        assert meta["camera"]["f_number"] == 2.0 and meta["camera"]["iso"] <= 800
        assert meta["camera"]["exposure_time_s"] <= 0.0222
        assert 18 * 4.8 / 23.1616 - 1e-6 <= meta["camera"]["focal_length_mm"] <= 35 * 4.8 / 23.1616


@pytest.mark.parametrize("spec, message", [
    ("split:val", "no split 'val'"),
    ("FILE:000010_c0", "scene 000010 is beyond --n 10"),
    ("FILE:scene-three", "not a scene id"),
    ("nowhere.txt", "no such id list"),
])
def test_bad_scene_lists_are_one_sentence(tmp_path, capsys, spec, message):
    if spec.startswith("FILE:"):
        (tmp_path / "ids.txt").write_text(spec[5:] + "\n")
        spec = str(tmp_path / "ids.txt")
    with pytest.raises(InputError, match=message):
        scene_subset(spec, 10, 2, 0)
    out = tmp_path / "never"
    assert main(["generate", "--n", "10", "--captures-per-scene", "2", "--scenes", spec,
                 "--out", str(out), "--width", "32", "--height", "24", "--quiet",
                 "--config", str(ROOT / "scenes" / "street.yaml")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()
