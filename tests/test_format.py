"""The format package: one camera parser, one writer and reader of each file, atomic writes."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from rawsight_format.atomic import atomic_path, atomic_write_bytes, remove_temporaries
from rawsight_format.camera import CameraSettings, parse_camera_value
from rawsight_format.coco import coco_dataset
from rawsight_format.errors import InputError
from rawsight_format.manifest import build_manifest, read_manifest, split_ids
from rawsight_format.schema import CATEGORIES, FORMAT, FORMAT_VERSION
from rawsight_format.voc import VocAnnotation, VocObject, parse_voc, voc_xml

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- camera values

@pytest.mark.parametrize("value, expected", [
    ("1/500", 0.002), (" 1/500 ", 0.002), ("0.002", 0.002), (400, 400.0), ("400", 400.0),
    (np.float32(0.5), 0.5), (np.int64(100), 100.0), (2.8, 2.8)])
def test_camera_values_parse_the_same_everywhere(value, expected):
    assert parse_camera_value(value, "x") == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("value", ["abc", "1/0", "-1", "0", float("nan"), float("inf"), True,
                                   None, [400], "1/-5"])
def test_bad_camera_values_are_one_sentence_naming_the_key(value):
    with pytest.raises(InputError, match=r"^meta/a\.json: iso is .*need a positive finite"):
        parse_camera_value(value, "iso", "meta/a.json")


def test_every_reader_of_camera_values_takes_a_fraction():
    from detector.data.camera import camera_vector
    from detector.engine.evaluate import parse_bins
    from synth.dataset.sweep import parse_values
    from synth.sensor.exposure import parse_exposure_config

    cam = {"iso": np.float32(400), "exposure_time_s": "1/500", "f_number": 8,
           "focal_length_mm": np.float64(35)}
    assert camera_vector(cam).tolist() == [400.0, 0.002, 8.0, 35.0]  # np.float32 accepted
    assert CameraSettings.from_mapping(cam).exposure_time_s == 0.002
    assert parse_bins(["exposure_time_s=1/500,1/30"])["exposure_time_s"] == (0.002, 1 / 30)
    assert parse_values("1/500,1/30", "exposure_time_s") == (0.002, 1 / 30)
    rule = parse_exposure_config({"mode": "fixed", "exposure_time_s": "1/500", "iso": 100,
                                  "f_number": 8})
    assert rule.exposure_time_s.values == (0.002,)
    with pytest.raises(InputError, match="--bins 'iso=100,-4': iso is '-4'"):
        parse_bins(["iso=100,-4"])
    with pytest.raises(InputError, match="no f_number"):
        CameraSettings.from_mapping({"iso": 1, "exposure_time_s": 1, "focal_length_mm": 1})


# --------------------------------------------------------------------------- files

def annotation() -> VocAnnotation:
    return VocAnnotation("a.png", 60, 40, 3, [
        VocObject("car", (0.0, 2.0, 10.0, 40.0)),
        VocObject("person", (20.0, 4.0, 24.0, 20.0), difficult=True, truncated=True,
                  occluded=True)], folder="rawsight",
        source={"database": "db & co", "annotation": "a", "image": "i"})


def test_voc_bytes_are_pinned_and_read_back():
    xml = voc_xml(annotation()).decode()
    assert xml.startswith("<annotation>\n\t<folder>rawsight</folder>\n\t<filename>a.png</filename>"
                          "\n\t<source>\n\t\t<database>db &amp; co</database>\n")
    assert "\t\t<bndbox>\n\t\t\t<xmin>1</xmin>\n\t\t\t<ymin>3</ymin>\n\t\t\t<xmax>10</xmax>" in xml
    assert xml.endswith("\t</object>\n</annotation>\n")
    back = parse_voc(xml.encode())
    assert back == annotation()
    with pytest.raises(InputError, match="object 1: box .* must be 4 finite numbers"):
        voc_xml(VocAnnotation("a.png", 6, 4, objects=[VocObject("car", (0, 0, float("nan"), 1))]))


def test_coco_conventions():
    coco = coco_dataset(["a"], {"a": annotation()}, {"a": "rgb/a.png"})
    assert [c["supercategory"] for c in coco["categories"]] == ["vehicle", "person", "vehicle"]
    easy, hard = coco["annotations"]
    assert (easy["iscrowd"], "ignore" in easy) == (0, False)
    assert (hard["iscrowd"], hard["ignore"], hard["truncated"], hard["occluded"]) == (1, 1, 1, 1)
    assert hard["bbox"] == [20.0, 4.0, 4.0, 16.0] and hard["area"] == 64.0
    assert coco["info"]["version"] == str(FORMAT_VERSION)


def test_manifest_reader_accepts_old_prepare_manifests_and_checks_splits(tmp_path):
    m = build_manifest(["a", "b"], source="synth", config={}, seed=0,
                       splits={"train": ["a"], "test": ["b"]}, per_category={"car": 2},
                       version="x")
    assert m["splits"] == {"train": "splits/train.txt", "test": "splits/test.txt"}
    assert m["counts"]["objects"] == 2 and m["counts"]["splits"] == {"train": 1, "test": 1}
    (tmp_path / "manifest.json").write_text(json.dumps(m))
    assert read_manifest(tmp_path)["ids"] == ["a", "b"]
    # written by detector prepare before the splits key was settled
    old = {"format": FORMAT, "format_version": 1, "source": "pascalraw", "ids": ["a"],
           "config": {"splits": ["train", "test"]}, "counts": {"objects": {"car": 1}}}
    (tmp_path / "manifest.json").write_text(json.dumps(old))
    assert read_manifest(tmp_path)["source"] == "pascalraw"
    (tmp_path / "manifest.json").write_text(json.dumps(dict(old, splits={"x": "../etc"})))
    with pytest.raises(InputError, match="split 'x' names '../etc'"):
        read_manifest(tmp_path)


def test_one_split_rule_with_groups():
    ids = [f"{s}_c{j}" for s in ("000", "001", "002", "003", "004") for j in (0, 1)]
    groups = [i.split("_")[0] for i in ids]
    s = split_ids(ids, 3, groups=groups)
    assert len(s["test"]) == 2 and s["test"][0].split("_")[0] == s["test"][1].split("_")[0]
    assert split_ids(list(reversed(ids)), 3, groups=list(reversed(groups))) == s
    with pytest.raises(InputError, match=r"test fraction must be in \[0, 1\)"):
        split_ids(ids, 0, test_fraction=1.0)


def test_atomic_path_leaves_the_old_file_or_the_new(tmp_path):
    target = atomic_write_bytes(tmp_path / "f.json", b"old")
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["f.json"]
    (tmp_path / ".f.json.0123.tmp").write_bytes(b"x")
    (tmp_path / ".plot.png.0123.tmp.png").write_bytes(b"x")
    (tmp_path / ".hidden").write_bytes(b"kept")
    assert sorted(p.name for p in remove_temporaries([tmp_path])) == \
        [".f.json.0123.tmp", ".plot.png.0123.tmp.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".hidden", "f.json"]


def test_synth_and_the_fixtures_write_the_same_format(tmp_path):
    from fixtures_canonical import make_canonical_dataset

    from synth.dataset.writer import DatasetWriter

    fixture = make_canonical_dataset(tmp_path / "fixture", n=3, size=(24, 32))
    writer = DatasetWriter(tmp_path / "synth")
    writer.write_item("000000", mosaic=np.full((24, 32), 100, np.uint16), cfa_pattern="RGGB",
                      black_level=64, white_level=4095, meta={},
                      camera={"iso": 100, "exposure_time_s": "1/100", "f_number": 8,
                              "focal_length_mm": 35},
                      objects=[{"class": "car", "box": [1, 1, 9, 7], "difficult": True}])
    writer.finalize(["000000"], config={}, seed=0)
    a, b = (json.loads((d / "manifest.json").read_text()) for d in (fixture, writer.root))
    assert set(a) == set(b) and set(a["counts"]) == set(b["counts"])
    ca, cb = (json.loads((d / "coco.json").read_text()) for d in (fixture, writer.root))
    assert ca["categories"] == cb["categories"] and set(ca) == set(cb)
    assert {k for ann in ca["annotations"] for k in ann} <= {k for k in cb["annotations"][0]}
    assert {c["id"]: c["name"] for c in cb["categories"]} == CATEGORIES


def _write_masked(writer, instances, objects):
    return writer.write_item("000000", mosaic=np.full((24, 32), 100, np.uint16),
                             cfa_pattern="RGGB", black_level=64, white_level=4095, meta={},
                             camera={"iso": 100, "exposure_time_s": "1/100", "f_number": 8,
                                     "focal_length_mm": 35},
                             objects=objects, instances=instances)


def test_masks_are_part_of_an_item(tmp_path):
    """An item's mask is committed with it, counts for completeness, is removed with a
    partial item, and an item rewritten without a mask loses the stale one."""
    from rawsight_format.masks import read_mask
    from synth.dataset.writer import DatasetWriter

    writer = DatasetWriter(tmp_path / "d")
    ids = np.zeros((24, 32), np.uint16)
    ids[2:6, 4:10] = 7   # the labelled object
    ids[10:12, 0:3] = 9  # an unlabelled one: not in the mask
    car = {"id": 7, "class": "car", "box": [4, 2, 10, 6], "visible_pixels": 24}
    meta = _write_masked(writer, ids, [car])
    assert meta["mask_file"] == "masks/000000.png"
    mask = read_mask(writer.root / "masks" / "000000.png", 32, 24)
    assert (mask == 7).sum() == 24 and not (mask == 9).any()
    writer.finalize(["000000"], config={}, seed=0)
    ann = json.loads((writer.root / "coco.json").read_text())["annotations"][0]
    assert ann["segmentation"]["size"] == [24, 32] and ann["area"] == 24.0
    (writer.root / "masks" / "000000.png").unlink()
    assert not writer.is_complete("000000")          # the meta names a missing mask
    _write_masked(writer, ids, [car])
    (writer.root / "meta" / "000000.json").unlink()    # as if killed before the commit
    assert writer.root / "masks" / "000000.png" in writer.remove_partial("000000")
    assert not list((writer.root / "masks").glob("*.png"))
    _write_masked(writer, ids, [car])
    meta = _write_masked(writer, None, [car])           # rewritten without a mask
    assert "mask_file" not in meta and not list((writer.root / "masks").glob("*.png"))
    writer.finalize(["000000"], config={}, seed=0)
    assert "segmentation" not in json.loads((writer.root / "coco.json").read_text())["annotations"][0]
    with pytest.raises(InputError, match="must match the mosaic"):
        _write_masked(writer, ids[:10], [car])


def test_bad_mask_files_are_one_sentence(tmp_path):
    from rawsight_format.masks import mask_png_bytes, read_mask

    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(InputError, match="junk.png: not a readable PNG mask"):
        read_mask(tmp_path / "junk.png", 32, 24)
    (tmp_path / "small.png").write_bytes(mask_png_bytes(np.zeros((4, 4), np.uint16)))
    with pytest.raises(InputError, match="small.png: the mask is 4 x 4, the item 32 x 24"):
        read_mask(tmp_path / "small.png", 32, 24)
    with pytest.raises(InputError, match="no such mask file"):
        read_mask(tmp_path / "absent.png", 32, 24)


def test_version_1_datasets_still_read(tmp_path):
    """Format 2 added optional masks; a version-1 dataset (the committed fixture) reads."""
    from rawsight_format.manifest import read_manifest

    fixture = Path(__file__).resolve().parents[1] / "datasets" / "fixtures" / "synth8"
    assert json.loads((fixture / "manifest.json").read_text())["format_version"] == 1
    assert len(read_manifest(fixture)["ids"]) == 8
    bad = tmp_path / "v9"
    bad.mkdir()
    doc = json.loads((fixture / "manifest.json").read_text())
    (bad / "manifest.json").write_text(json.dumps({**doc, "format_version": 9}))
    with pytest.raises(InputError, match="format_version 9 is not supported"):
        read_manifest(bad)


# --------------------------------------------------------------------------- one writer

def calls_and_imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            owner = node.func.value
            yield f"{getattr(owner, 'id', '?')}.{node.func.attr}"
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "version" and \
                node.args and getattr(node.args[0], "value", None) == "rawsight":
            yield "the rawsight version lookup"
        elif isinstance(node, ast.Import):
            yield from (f"import {a.name}" for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield from (f"from {node.module} import {a.name}" for a in node.names)
        elif isinstance(node, ast.Constant) and node.value == FORMAT:
            yield "the format name"


def test_only_the_format_package_renames_files_or_writes_the_format():
    """Atomic renames, temp files, XML, the format's name and the version live in one place."""
    banned = {"os.replace", "os.rename", "tempfile.mkstemp", "import xml.etree.ElementTree",
              "from xml.sax.saxutils import escape", "the rawsight version lookup",
              "the format name"}
    found = []
    for package in ("synth", "detector", "benchmarks"):
        for path in sorted((ROOT / package).rglob("*.py")):
            hits = banned & set(calls_and_imports(path))
            found += [f"{path.relative_to(ROOT)}: {h}" for h in sorted(hits)]
    assert found == []
    # and the check can fail: the format package itself does these things
    inside = {h for p in (ROOT / "rawsight_format").rglob("*.py") for h in calls_and_imports(p)}
    assert {"os.replace", "import xml.etree.ElementTree", "the format name",
            "the rawsight version lookup"} <= inside


# --------------------------------------------------------------------------- YAML files


def test_one_yaml_reader_for_profiles_scene_configs_and_experiments(tmp_path):
    import detector.experiment.runner as experiment
    import synth.scene.config as scene_config
    import synth.sensor.profiles as profiles
    from rawsight_format.yamlio import read_yaml

    # the three readers are the one guarded reader
    assert scene_config.read_yaml is profiles.read_yaml is experiment.read_yaml is read_yaml
    bad = {"latin1.yaml": "name: caf\xe9\n".encode("latin-1"),
           "deep.yaml": b"[" * 20000,
           "broken.yaml": b"camera: [1, 2\n"}
    expected = {"latin1.yaml": "not a UTF-8 text file, so not a scene config",
                "deep.yaml": "not valid YAML (nested too deeply)",
                "broken.yaml": "not valid YAML (line 2): expected ',' or ']'"}
    for name, data in bad.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(InputError) as err:
            read_yaml(tmp_path / name, "scene config")
        message = str(err.value)
        assert message.startswith(f"{tmp_path / name}: {expected[name]}") and "\n" not in message
    with pytest.raises(InputError, match="cannot read the experiment file .No such file"):
        read_yaml(tmp_path / "missing.yaml", "experiment file")
    with pytest.raises(InputError, match="so not an experiment file"):
        read_yaml(tmp_path / "latin1.yaml", "experiment file")
    with pytest.raises(InputError, match="latin1.yaml: not a UTF-8 text file, so not a sensor"):
        profiles.load_profile(tmp_path / "latin1.yaml")
    (tmp_path / "empty.yaml").write_text("")
    assert read_yaml(tmp_path / "empty.yaml", "scene config") is None
