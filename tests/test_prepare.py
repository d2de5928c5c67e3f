"""``detector prepare pascalraw`` on a PASCAL-RAW-shaped tree, raw file reading, VOC XML."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import rawpy
from fixtures_canonical import make_pascalraw_tree

from detector.cli import main as detector_main
from detector.data.bayer import PATTERNS, downsample_bayer, rggb_crop
from detector.data.dataset import RawDetectionDataset
from detector.data.prepare import prepare_pascalraw
from detector.data.rawio import downsample_raw_file, read_raw_mosaic
from detector.errors import InputError
from rawsight_format.manifest import split_ids
from rawsight_format.rawmeta import read_raw_metadata
from rawsight_format.voc import parse_voc, read_voc, voc_xml
from synth.sensor.dng import write_dng

GOOD = ("2014_000001", "2014_000061", "2014_000111")


def _xml_boxes(path: Path) -> list[tuple[str, list[int]]]:
    """(name, [xmin, ymin, xmax, ymax]) straight from the XML text, no project code."""
    import xml.etree.ElementTree as ET

    out = []
    for o in ET.parse(path).getroot().findall("object"):
        bb = o.find("bndbox")
        out.append((o.find("name").text.strip(),
                    [int(bb.find(k).text) for k in ("xmin", "ymin", "xmax", "ymax")]))
    return out


@pytest.fixture(scope="module")
def tree(tmp_path_factory, pascalraw_annotations):
    root = tmp_path_factory.mktemp("pascalraw")
    t = make_pascalraw_tree(root, [pascalraw_annotations / f"{i}.xml" for i in GOOD],
                            black_levels=(0, 128))
    ann = root / "annotations"
    raw = root / "original" / "raw"
    src = pascalraw_annotations
    # unknown class (the NEF is never decoded: the XML is checked first)
    (ann / "2014_000002.xml").write_text((src / "2014_000002.xml").read_text()
                                         .replace("<name>person</name>", "<name>dog</name>"))
    (raw / "2014_000002.nef").write_bytes(b"never read")
    # box outside the 600 x 400 image
    (ann / "2014_000003.xml").write_text((src / "2014_000003.xml").read_text()
                                         .replace("<xmax>532</xmax>", "<xmax>700</xmax>"))
    (raw / "2014_000003.nef").write_bytes(b"never read")
    # valid XML, undecodable NEF
    shutil.copyfile(src / "2014_000004.xml", ann / "2014_000004.xml")
    (raw / "2014_000004.nef").write_bytes(b"II*\x00" + b"\x00" * 500)
    # XML that does not parse
    (ann / "2014_000005.xml").write_text((src / "2014_000005.xml").read_text()[:300])
    (raw / "2014_000005.nef").write_bytes(b"never read")
    # annotation without a NEF
    shutil.copyfile(src / "2014_000007.xml", ann / "2014_000007.xml")
    return t


@pytest.fixture(scope="module")
def prepared(tree, tmp_path_factory):
    out = tmp_path_factory.mktemp("prepared") / "pascalraw"
    rc = detector_main(["prepare", "pascalraw", "--root", str(tree.root), "--out", str(out),
                        "--workers", "2", "--no-progress"])
    return out, rc


def test_prepare_reports_and_skips_bad_items(prepared):
    out, rc = prepared
    assert rc == 2  # something was skipped
    report = json.loads((out / "prepare-report.json").read_text())
    assert report["counts"]["prepared"] == 3 and report["counts"]["in_dataset"] == 3
    problems = {s["id"]: s for s in report["skipped"]}
    assert set(problems) == {"2014_000002", "2014_000003", "2014_000004", "2014_000005",
                             "2014_000007"}
    assert "unknown class 'dog'" in problems["2014_000002"]["problem"]
    assert problems["2014_000002"]["file"].endswith("2014_000002.xml")
    assert "outside the 600 x 400 image" in problems["2014_000003"]["problem"]
    assert "LibRaw" in problems["2014_000004"]["problem"]
    assert problems["2014_000004"]["file"].endswith("2014_000004.nef")
    assert "does not parse" in problems["2014_000005"]["problem"]
    assert "no raw file" in problems["2014_000007"]["problem"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["ids"] == list(GOOD) and manifest["source"] == "pascalraw"
    for bad in problems:
        assert not (out / "meta" / f"{bad}.json").exists()


def test_prepared_values_equal_downsample_of_input(prepared, tree):
    out, _ = prepared
    for nef in tree.nefs:
        arr = np.load(out / "raw" / f"{nef.id}.npy", allow_pickle=False)
        assert arr.dtype == np.float32 and arr.shape == (400, 600)
        expected = downsample_bayer(nef.mosaic, "RGGB", 10, (6, 6, 16, 18)) - np.float32(nef.black_level)
        np.testing.assert_array_equal(arr, expected)
        meta = json.loads((out / "meta" / f"{nef.id}.json").read_text())
        assert (meta["black_level"], meta["white_level"]) == (0.0, nef.white_level - nef.black_level)
        assert (meta["width"], meta["height"], meta["cfa_pattern"]) == (600, 400, "RGGB")
        # the four settings equal what the file's EXIF says
        assert meta["camera"]["iso"] == nef.camera["iso"]
        assert meta["camera"]["exposure_time_s"] == pytest.approx(nef.camera["exposure_time_s"],
                                                                  rel=1e-12)
        assert meta["camera"]["f_number"] == pytest.approx(nef.camera["f_number"], rel=1e-9)
        assert meta["camera"]["focal_length_mm"] == nef.camera["focal_length_mm"]
        exif = read_raw_metadata(nef.path)
        assert meta["camera"] == exif.camera()


def test_prepared_boxes_follow_documented_conversion(prepared, tree):
    out, _ = prepared
    coco = json.loads((out / "coco.json").read_text())
    by_image = {}
    for a in coco["annotations"]:
        by_image.setdefault(a["image_id"], []).append(a)
    images = {im["rawsight_id"]: im for im in coco["images"]}
    for k, nef in enumerate(tree.nefs):
        original = _xml_boxes(nef.xml)
        # output VOC: PASCAL RAW's 1-based inclusive numbers, unchanged at 400 x 600
        assert _xml_boxes(out / "annotations" / f"{nef.id}.xml") == original
        ann = read_voc(out / "annotations" / f"{nef.id}.xml")
        assert ann.filename == f"{nef.id}.png" and (ann.width, ann.height, ann.depth) == (600, 400, 3)
        assert [o.box for o in ann.objects] == [(b[0] - 1, b[1] - 1, b[2], b[3]) for _, b in original]
        # COCO: [x1, y1, w, h] with x1 = xmin - 1, w = xmax - xmin + 1
        im = images[nef.id]
        assert im["id"] == k + 1 and (im["width"], im["height"]) == (600, 400)
        got = [(a["category_id"], a["bbox"]) for a in by_image[im["id"]]]
        names = {"car": 1, "person": 2, "bicycle": 3}
        assert got == [(names[n], [b[0] - 1, b[1] - 1, b[2] - b[0] + 1, b[3] - b[1] + 1])
                       for n, b in original]
        from PIL import Image

        with Image.open(out / "rgb" / f"{nef.id}.png") as png:
            assert png.size == (600, 400) and png.mode == "RGB"


def test_splits_and_imagesets(prepared, tree):
    out, _ = prepared
    train = (out / "splits" / "train.txt").read_text().split()
    test = (out / "splits" / "test.txt").read_text().split()
    assert sorted(train + test) == list(GOOD) and not set(train) & set(test)
    # the split is drawn over all ids found (bad ones included), so fixing a bad file
    # later does not reshuffle the others
    all_found = list(GOOD) + ["2014_000002", "2014_000003", "2014_000004", "2014_000005",
                              "2014_000007"]
    drawn = split_ids(all_found, seed=0, test_fraction=0.2)
    tr, te = drawn["train"], drawn["test"]
    assert train == [i for i in tr if i in GOOD] and test == [i for i in te if i in GOOD]
    assert len(te) == 2 and len(tr) == 6
    assert split_ids(sorted(all_found), seed=0) == drawn  # order of the ids does not matter
    assert any(split_ids(all_found, seed=s) != drawn for s in (1, 2, 3))  # the seed matters
    # ImageSets/Main lists, restricted to what was prepared
    assert (out / "splits" / "imagesets_train.txt").read_text().split() == [GOOD[0]]
    assert (out / "splits" / "imagesets_val.txt").read_text().split() == list(GOOD[1:])


def test_prepared_dataset_loads(prepared, tree):
    out, _ = prepared
    ds = RawDetectionDataset(out, "mosaic")
    image, target, camera = ds[1]
    nef = tree.nefs[1]
    expected = downsample_bayer(nef.mosaic) - np.float32(nef.black_level)
    expected = np.clip(expected / np.float32(nef.white_level - nef.black_level), 0, 1)
    np.testing.assert_allclose(image[0].numpy(), expected, rtol=1e-6, atol=1e-7)
    assert camera.tolist() == pytest.approx([nef.camera[k] for k in
                                             ("iso", "exposure_time_s", "f_number",
                                              "focal_length_mm")], rel=1e-6)
    assert target["boxes"].shape[1] == 4 and len(target["labels"]) == len(_xml_boxes(nef.xml))
    rgb = RawDetectionDataset(out, "rgb", split="train")
    assert rgb[0][0].shape == (3, 400, 600)


def test_resume_reuses_and_redoes_only_missing(prepared, tree, tmp_path):
    out, _ = prepared
    work = tmp_path / "copy"
    shutil.copytree(out, work)
    before = {p: (work / "raw" / p).read_bytes() for p in ("2014_000001.npy", "2014_000111.npy")}
    (work / "meta" / "2014_000061.json").unlink()  # as if interrupted before its meta
    report = prepare_pascalraw(tree.root, work, progress=False)
    assert report["counts"]["prepared"] == 1 and report["counts"]["reused"] == 2
    assert json.loads((work / "meta" / "2014_000061.json").read_text())["id"] == "2014_000061"
    for p, data in before.items():
        assert (work / "raw" / p).read_bytes() == data
    np.testing.assert_array_equal(np.load(work / "raw" / "2014_000061.npy"),
                                  np.load(out / "raw" / "2014_000061.npy"))
    assert (work / "manifest.json").read_bytes() == (out / "manifest.json").read_bytes()
    assert (work / "coco.json").read_bytes() == (out / "coco.json").read_bytes()
    assert not list(work.rglob("*.tmp"))
    # other settings: nothing is reused
    report = prepare_pascalraw(tree.root, work, progress=False, crop=(4, 8, 16, 18))
    assert report["counts"]["reused"] == 0


def test_prepare_cli_errors(tmp_path):
    proc_rc = detector_main(["prepare", "pascalraw", "--root", str(tmp_path / "nope"),
                             "--out", str(tmp_path / "o")])
    assert proc_rc == 2
    (tmp_path / "empty" / "original" / "raw").mkdir(parents=True)
    with pytest.raises(InputError, match="no annotations folder"):
        prepare_pascalraw(tmp_path / "empty", tmp_path / "o")
    with pytest.raises(InputError, match="even integer"):
        prepare_pascalraw(tmp_path / "empty", tmp_path / "o", factor=5)


# -- raw files -------------------------------------------------------------------------------

@pytest.mark.parametrize("pattern", PATTERNS)
def test_downsample_raw_file_all_patterns(tmp_path, pattern):
    rng = np.random.default_rng(PATTERNS.index(pattern))
    m = rng.integers(60, 4000, (52, 86)).astype(np.uint16)
    path = write_dng(tmp_path / "x.dng", m, cfa_pattern=pattern, black_level=60,
                     white_level=4000, iso=800, exposure_time_s=1 / 125, f_number=2.8,
                     focal_length_mm=24)
    crop = (2, 2, 2, 4)
    img = downsample_raw_file(path, factor=4, crop=crop)
    assert img.cfa_pattern == "RGGB" and img.source_cfa_pattern == pattern
    assert img.crop == rggb_crop(pattern, crop) and img.source_shape == (52, 86)
    np.testing.assert_allclose(img.mosaic, downsample_bayer(m, pattern, 4, crop) - 60, rtol=1e-6)
    assert img.white_level == 4000 - 60 and img.camera["iso"] == 800
    # constant per colour in any pattern -> RGGB output, black subtracted
    letters = {"R": 1000, "G": 2000, "B": 3000}
    cell = np.array([[letters[pattern[0]], letters[pattern[1]]],
                     [letters[pattern[2]], letters[pattern[3]]]], dtype=np.uint16)
    path = write_dng(tmp_path / "c.dng", np.tile(cell, (26, 43)), cfa_pattern=pattern,
                     black_level=60, white_level=4000, iso=100, exposure_time_s=0.01,
                     f_number=4, focal_length_mm=50)
    c = downsample_raw_file(path, factor=4, crop=crop).mosaic
    assert np.all(c[0::2, 0::2] == 940) and np.all(c[1::2, 1::2] == 2940)
    assert np.all(c[0::2, 1::2] == 1940) and np.all(c[1::2, 0::2] == 1940)
    full = read_raw_mosaic(path)
    assert full.cfa_pattern == pattern and full.mosaic.dtype == np.float32
    np.testing.assert_array_equal(full.mosaic, np.tile(cell, (26, 43)).astype(np.float32) - 60)


def test_raw_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.nef"
    bad.write_bytes(b"not a raw file" * 10)
    with pytest.raises(InputError, match=str(bad)):
        downsample_raw_file(bad)
    with pytest.raises(InputError, match="no such file"):
        read_raw_mosaic(tmp_path / "missing.nef")
    small = write_dng(tmp_path / "s.dng", np.zeros((40, 40), np.uint16), iso=100,
                      exposure_time_s=0.01, f_number=4, focal_length_mm=50)
    with pytest.raises(InputError, match=f"{small}.*multiples of 2 x factor"):
        downsample_raw_file(small)


def test_real_camera_file_with_another_pattern(realraw):
    # Panasonic LX3: BGGR, black level 15, so the crop is shifted by a row and a column.
    # (Not the Canon 350D DNG: its image data are truncated, and LibRaw then computes its
    # black level from uninitialised memory; the value changes with what the process
    # allocated before. Our reader rejects such a level with a clear error.)
    lx3 = downsample_raw_file(realraw / "panasonic-lx3.rw2", factor=10, crop=(6, 8, 12, 12))
    assert lx3.source_cfa_pattern == "BGGR" and lx3.crop == (7, 7, 13, 11)
    assert lx3.mosaic.shape == (274, 364) and lx3.black_level == 15
    with rawpy.imread(str(realraw / "panasonic-lx3.rw2")) as raw:
        visible = raw.raw_image_visible.copy()
        assert raw.raw_colors_visible[7, 13] == 0  # the shifted crop starts on red
    expected = downsample_bayer(visible, "BGGR", 10, (6, 8, 12, 12)) - 15
    np.testing.assert_allclose(lx3.mosaic, expected, rtol=1e-6)


# -- VOC XML ---------------------------------------------------------------------------------

def test_sample_annotations_parse_with_documented_conversion(pascalraw_annotations):
    files = sorted(pascalraw_annotations.glob("*.xml"))
    assert len(files) == 10
    for f in files:
        ann = read_voc(f)
        assert (ann.width, ann.height) == (600, 400) and ann.filename.endswith(".png")
        raw = _xml_boxes(f)
        assert [o.box for o in ann.objects] == [(b[0] - 1, b[1] - 1, b[2], b[3]) for _, b in raw]
        assert [o.name for o in ann.objects] == [n for n, _ in raw]
        again = parse_voc(voc_xml(ann), "round trip")
        assert [(o.name, o.box, o.difficult, o.pose) for o in again.objects] == \
            [(o.name, o.box, o.difficult, o.pose) for o in ann.objects]


@pytest.mark.parametrize("edit,match", [
    (lambda s: s.replace("<xmin>183</xmin>", "<xmin>600</xmin>"), "empty box"),
    (lambda s: s.replace("<ymin>1</ymin>", "<ymin>0</ymin>"), "outside"),
    (lambda s: s.replace("<xmax>592</xmax>", "<xmax>a lot</xmax>"), "not a number"),
    (lambda s: s.replace("<size>", "<sighs>").replace("</size>", "</sighs>"), "<size> is missing"),
    (lambda s: '<!DOCTYPE x [<!ENTITY a "b">]>' + s, "DOCTYPE"),
    (lambda s: s.replace("<name>car</name>", "<name>tram</name>"), "unknown class 'tram'"),
])
def test_bad_xml_is_a_clear_error(pascalraw_annotations, tmp_path, edit, match):
    text = (pascalraw_annotations / "2014_000001.xml").read_text()
    p = tmp_path / "a.xml"
    p.write_text(edit(text))
    with pytest.raises(InputError, match=match) as info:
        read_voc(p)
    assert str(p) in str(info.value)
