"""The canonical dataset writer: format conventions, readers, atomic commits, determinism."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from rawsight_format import folder as format_folder
from rawsight_format.manifest import split_ids
from rawsight_format.schema import CATEGORIES
from synth.dataset.writer import DatasetWriter
from synth.errors import InputError

H, W = 24, 32
CAMERA = {"iso": 400.0, "exposure_time_s": 1 / 250, "f_number": 5.6, "focal_length_mm": 35.0}


def labels(k: int):
    return [
        {"id": 1, "class": "car", "box": [2, 3, 12, 9], "visible_pixels": 50,
         "truncated": False, "occlusion": 0.1, "difficult": False},
        {"id": 2, "class": "person", "box": [20.0, 4.0, 24.0, 20.0], "visible_pixels": 40,
         "truncated": True, "occlusion": 0.5, "difficult": k % 2 == 1},
    ][: 1 + k % 2]


def write(writer: DatasetWriter, k: int, **kw):
    rng = np.random.default_rng(k)
    mosaic = rng.integers(64, 4000, (H, W)).astype(np.uint16)
    rgb = rng.integers(0, 256, (H, W, 3)).astype(np.uint8)
    return writer.write_item(f"{k:06d}", mosaic=mosaic, cfa_pattern="RGGB", black_level=64,
                             white_level=4095, camera=CAMERA, objects=labels(k),
                             meta={"seed": k, "scene": {"lighting": "sunsky"}}, rgb=rgb,
                             make="NIKON CORPORATION", model="NIKON D3200", **kw), mosaic


@pytest.fixture()
def dataset(tmp_path):
    writer = DatasetWriter(tmp_path / "d")
    mosaics = {f"{k:06d}": write(writer, k)[1] for k in range(5)}
    ids = sorted(mosaics)
    writer.finalize(ids, config={"generator": "test"}, seed=3)
    return writer.root, ids, mosaics


def test_category_ids_match_the_detector():
    from detector.data import CATEGORIES as DETECTOR_CATEGORIES

    assert CATEGORIES == DETECTOR_CATEGORIES == {1: "car", 2: "person", 3: "bicycle"}


def test_layout_manifest_and_meta_follow_the_format(dataset):
    from rawsight_format.manifest import read_manifest

    root, ids, _ = dataset
    for sub, ext in (("raw", "dng"), ("rgb", "png"), ("annotations", "xml"), ("meta", "json")):
        assert sorted(p.stem for p in (root / sub).iterdir()) == ids
        assert all(p.suffix == f".{ext}" for p in (root / sub).iterdir())
    m = read_manifest(root)
    assert (m["format"], m["format_version"], m["source"], m["count"], m["ids"], m["seed"]) == \
        ("rawsight-dataset", 2, "synth", 5, ids, 3)
    assert m["categories"] == {"1": "car", "2": "person", "3": "bicycle"}
    meta = json.loads((root / "meta" / "000001.json").read_text())
    assert meta["raw_file"] == "raw/000001.dng" and meta["rgb_file"] == "rgb/000001.png"
    assert (meta["width"], meta["height"], meta["cfa_pattern"]) == (W, H, "RGGB")
    assert (meta["black_level"], meta["white_level"]) == (64.0, 4095.0)
    assert meta["camera"] == CAMERA and meta["seed"] == 1 and meta["source"] == "synth"


def test_dng_reads_back_bit_exactly_with_its_settings(dataset):
    import rawpy

    from rawsight_format.rawmeta import read_raw_metadata

    root, ids, mosaics = dataset
    with rawpy.imread(str(root / "raw" / "000002.dng")) as raw:
        assert np.array_equal(raw.raw_image_visible, mosaics["000002"])
    meta = read_raw_metadata(root / "raw" / "000002.dng")
    assert meta.camera() == CAMERA and meta.cfa_pattern == "RGGB"
    assert (meta.black_level, meta.white_level, meta.model) == (64.0, 4095.0, "NIKON D3200")


def test_voc_uses_pascal_raw_conventions(dataset):
    from rawsight_format.voc import read_voc

    root, _, _ = dataset
    tree = ET.parse(root / "annotations" / "000001.xml").getroot()
    assert tree.findtext("filename") == "000001.png"
    assert [tree.findtext(f"size/{k}") for k in ("width", "height", "depth")] == [str(W), str(H), "3"]
    objs = tree.findall("object")
    box = objs[0].find("bndbox")
    # internal [2, 3, 12, 9] (x2, y2 exclusive) -> 1-based inclusive
    assert [int(box.findtext(k)) for k in ("xmin", "ymin", "xmax", "ymax")] == [3, 4, 12, 9]
    assert [o.findtext("difficult") for o in objs] == ["0", "1"]
    assert [o.findtext("occluded") for o in objs] == ["0", "1"]
    assert [o.findtext("truncated") for o in objs] == ["0", "1"]
    ann = read_voc(root / "annotations" / "000001.xml")  # the detector's VOC reader
    assert ann.objects[0].box == (2.0, 3.0, 12.0, 9.0) and ann.objects[1].difficult


def test_coco_opens_in_pycocotools_with_the_format_conventions(dataset):
    from pycocotools.coco import COCO

    root, ids, _ = dataset
    coco = COCO(str(root / "coco.json"))
    assert sorted(coco.getImgIds()) == [1, 2, 3, 4, 5]
    img = coco.loadImgs(2)[0]
    assert (img["file_name"], img["rawsight_id"], img["width"], img["height"]) == \
        ("rgb/000001.png", "000001", W, H)
    anns = coco.loadAnns(coco.getAnnIds(imgIds=2))
    assert anns[0]["bbox"] == [2.0, 3.0, 10.0, 6.0] and anns[0]["area"] == 60.0
    assert anns[0]["category_id"] == 1 and anns[0]["iscrowd"] == 0
    assert anns[1]["iscrowd"] == 1 and anns[1]["ignore"] == 1  # difficult
    assert {c["id"]: c["name"] for c in coco.loadCats(coco.getCatIds())} == CATEGORIES


def test_splits_are_a_seeded_80_20_partition(dataset):
    root, ids, _ = dataset
    train = (root / "splits" / "train.txt").read_text().split()
    test = (root / "splits" / "test.txt").read_text().split()
    assert sorted(train + test) == ids and len(test) == 1 and not set(train) & set(test)
    many = [f"{i:06d}" for i in range(100)]
    a, b, c = split_ids(many, 0), split_ids(many, 0), split_ids(many, 1)
    assert a == b and a != c and len(a["test"]) == 20 and len(a["train"]) == 80


def test_same_item_same_bytes(tmp_path):
    a, b = DatasetWriter(tmp_path / "a"), DatasetWriter(tmp_path / "b")
    write(a, 3)
    write(b, 3)
    written = [key for key, path in a.paths("000003").items() if path.exists()]
    assert written == [key for key, path in b.paths("000003").items() if path.exists()]
    assert {"raw", "rgb", "annotation", "meta"} <= set(written)
    for key in written:
        assert a.paths("000003")[key].read_bytes() == b.paths("000003")[key].read_bytes(), key


def test_an_interrupted_item_is_not_committed_and_is_cleaned(tmp_path, monkeypatch):
    writer = DatasetWriter(tmp_path / "d")
    real = format_folder.os.replace

    def dying(src, dst):
        if str(dst).endswith(".json"):  # every other file of the item is in place by now
            raise KeyboardInterrupt
        return real(src, dst)

    monkeypatch.setattr(format_folder.os, "replace", dying)
    with pytest.raises(KeyboardInterrupt):
        write(writer, 0)
    monkeypatch.setattr(format_folder.os, "replace", real)
    assert not writer.is_complete("000000")  # not committed, and none of its files is left
    assert not any(p.exists() for p in writer.paths("000000").values())
    assert writer.clean_temporaries() == []
    # a process killed outright leaves only temporaries, which the next run deletes
    (writer.root / "meta" / ".000000.json.abc123.tmp").write_bytes(b"{")
    assert [p.name for p in writer.clean_temporaries()] == [".000000.json.abc123.tmp"]
    write(writer, 0)
    assert writer.is_complete("000000")


def test_bad_items_are_refused_before_any_file_is_written(tmp_path):
    writer = DatasetWriter(tmp_path / "d")
    mosaic = np.zeros((H, W), np.uint16)
    with pytest.raises(InputError, match="unknown object class 'truck'"):
        writer.write_item("000000", mosaic=mosaic, cfa_pattern="RGGB", black_level=0,
                          white_level=4095, camera=CAMERA, meta={},
                          objects=[{"class": "truck", "box": [0, 0, 4, 4]}])
    with pytest.raises(InputError, match=r"id '\.\./x' must match"):
        writer.write_item("../x", mosaic=mosaic, cfa_pattern="RGGB", black_level=0,
                          white_level=4095, camera=CAMERA, meta={}, objects=[])
    with pytest.raises(InputError, match="NaN"):
        writer.write_item("000000", mosaic=mosaic, cfa_pattern="RGGB", black_level=0,
                          white_level=4095, camera=CAMERA, meta={},
                          objects=[{"class": "car", "box": [0, float("nan"), 4, 4]}])
    assert not (tmp_path / "d").exists() or not any((tmp_path / "d").rglob("*.*"))
