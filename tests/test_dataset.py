"""RawDetectionDataset over canonical datasets, specs and weighted mixes, camera stats, stats."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import rawpy
import torch
from fixtures_canonical import make_canonical_dataset
from torch.utils.data import DataLoader, WeightedRandomSampler

from detector.cli import main as detector_main
from detector.data.augment import Compose, RandomHorizontalFlip
from detector.data.bayer import pack_rggb
from detector.data.camera import CameraStats
from detector.data.dataset import RawDetectionDataset, collate
from detector.data.spec import DataSpec, build_dataset, parse_data_spec
from detector.errors import InputError
from rawsight_format.voc import read_voc

KEYS = ("iso", "exposure_time_s", "f_number", "focal_length_mm")


@pytest.fixture(scope="module")
def synth_ds(tmp_path_factory) -> Path:
    return make_canonical_dataset(tmp_path_factory.mktemp("synth") / "ds", n=8, size=(40, 60),
                                  source="synth", raw_format="dng", seed=0)


@pytest.fixture(scope="module")
def real_ds(tmp_path_factory) -> Path:
    return make_canonical_dataset(tmp_path_factory.mktemp("real") / "ds", n=5, size=(40, 60),
                                  source="pascalraw", raw_format="npy", seed=1)


def _meta(root: Path, item_id: str) -> dict:
    return json.loads((root / "meta" / f"{item_id}.json").read_text())


@pytest.mark.parametrize("which", ["synth_ds", "real_ds"])
def test_three_representations(which, request):
    root = request.getfixturevalue(which)
    mosaic_ds = RawDetectionDataset(root, "mosaic")
    packed_ds = RawDetectionDataset(root, "packed")
    rgb_ds = RawDetectionDataset(root, "rgb")
    assert len(mosaic_ds) == len(packed_ds) == len(rgb_ds) == len(mosaic_ds.ids)
    manifest_ids = json.loads((root / "manifest.json").read_text())["ids"]
    for i, item_id in enumerate(mosaic_ds.ids):
        meta = _meta(root, item_id)
        img, tgt, cam = mosaic_ds[i]
        # values: the stored raw normalised by the meta's black and white level
        raw_path = root / meta["raw_file"]
        if raw_path.suffix == ".dng":
            with rawpy.imread(str(raw_path)) as raw:
                stored = raw.raw_image_visible.astype(np.float64)
        else:
            stored = np.load(raw_path).astype(np.float64)
        expected = np.clip((stored - meta["black_level"]) /
                           (meta["white_level"] - meta["black_level"]), 0, 1)
        assert img.shape == (1, 40, 60) and img.dtype == torch.float32
        np.testing.assert_allclose(img[0].numpy(), expected, rtol=1e-5, atol=1e-6)
        # targets in torchvision's format, from the VOC file
        ann = read_voc(root / "annotations" / f"{item_id}.xml")
        boxes = torch.tensor([o.box for o in ann.objects], dtype=torch.float32).reshape(-1, 4)
        assert torch.equal(tgt["boxes"], boxes) and tgt["boxes"].dtype == torch.float32
        assert tgt["labels"].tolist() == [{"car": 1, "person": 2, "bicycle": 3}[o.name]
                                          for o in ann.objects]
        assert tgt["labels"].dtype == torch.int64 and tgt["iscrowd"].dtype == torch.int64
        assert tgt["iscrowd"].tolist() == [int(o.difficult) for o in ann.objects]
        assert tgt["image_id"].item() == manifest_ids.index(item_id) + 1
        assert tgt["image_id"].dtype == torch.int64 and tgt["image_id"].ndim == 0
        assert torch.allclose(tgt["area"], (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1]))
        # camera: physical, from the meta
        assert cam.dtype == torch.float32 and cam.shape == (4,)
        assert cam.tolist() == pytest.approx([meta["camera"][k] for k in KEYS], rel=1e-6)
        # packed: the same numbers in 4 planes; boxes halved
        pimg, ptgt, pcam = packed_ds[i]
        assert pimg.shape == (4, 20, 30) and torch.equal(pimg, pack_rggb(img[0]))
        assert torch.equal(ptgt["boxes"], tgt["boxes"] / 2) and torch.equal(pcam, cam)
        assert torch.allclose(ptgt["area"], tgt["area"] / 4)
        # rgb: the PNG / 255
        rimg, rtgt, _ = rgb_ds[i]
        from PIL import Image

        png = np.asarray(Image.open(root / meta["rgb_file"]).convert("RGB"))
        assert rimg.shape == (3, 40, 60)
        assert torch.allclose(rimg, torch.from_numpy(png.copy()).permute(2, 0, 1).float() / 255)
        assert torch.equal(rtgt["boxes"], tgt["boxes"])
    assert mosaic_ds.image_size(0) == rgb_ds.image_size(0) == (40, 60)
    assert packed_ds.image_size(0) == (20, 30)
    cams = mosaic_ds.camera_vectors()
    assert cams.shape == (len(mosaic_ds), 4) and cams.dtype == np.float64
    assert mosaic_ds.meta(0)["id"] == mosaic_ds.ids[0] and "_path" not in mosaic_ds.meta(0)


def test_objects_are_where_the_boxes_say(synth_ds):
    # the fixture paints each object as a bright rectangle over a dark background
    ds = RawDetectionDataset(synth_ds, "mosaic")
    checked = 0
    for i in range(len(ds)):
        img, tgt, _ = ds[i]
        for b in tgt["boxes"].long().tolist():
            inside = img[0, b[1]:b[3], b[0]:b[2]]
            assert inside.numel() > 0 and float(inside.min()) > 0.1
            checked += 1
    assert checked > 0


def test_splits_ids_and_collate(synth_ds):
    train = RawDetectionDataset(synth_ds, split="train")
    test = RawDetectionDataset(synth_ds, split="test")
    assert train.ids == (synth_ds / "splits" / "train.txt").read_text().split()
    assert not set(train.ids) & set(test.ids) and len(train) + len(test) == 8
    sub = RawDetectionDataset(synth_ds, ids=[test.ids[0]])
    assert len(sub) == 1 and sub[0][1]["image_id"] == test[0][1]["image_id"]
    loader = DataLoader(train, batch_size=3, collate_fn=collate, num_workers=0)
    images, targets, cameras = next(iter(loader))
    assert len(images) == len(targets) == 3 and cameras.shape == (3, 4)
    assert cameras.dtype == torch.float32
    assert torch.equal(cameras[1], train[1][2])


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


def test_bad_input_is_a_clear_error(synth_ds, tmp_path):
    with pytest.raises(InputError, match=r"splits/val\.txt: no such split file"):
        RawDetectionDataset(synth_ds, split="val")
    with pytest.raises(InputError, match="unknown representation 'bayer'"):
        RawDetectionDataset(synth_ds, "bayer")
    with pytest.raises(InputError, match="fill policy"):
        RawDetectionDataset(synth_ds, fill_policy="zero")
    with pytest.raises(InputError, match="must match"):
        RawDetectionDataset(synth_ds, ids=["../000001"])
    with pytest.raises(InputError, match="not in"):
        RawDetectionDataset(synth_ds, ids=["999999"])
    with pytest.raises(InputError, match="must match"):
        RawDetectionDataset(synth_ds, split="../splits/train")
    with pytest.raises(InputError, match="no such dataset folder"):
        RawDetectionDataset(tmp_path / "nothing")

    ds = _copy(synth_ds, tmp_path / "a")
    (ds / "splits" / "evil.txt").write_text("000001\n../../etc/passwd\n")
    with pytest.raises(InputError, match=r"evil\.txt: id '\.\./\.\./etc/passwd' must match"):
        RawDetectionDataset(ds, split="evil")
    (ds / "meta" / "000002.json").write_text('{"id": "000002", "width": 60,')
    with pytest.raises(InputError, match=r"meta/000002\.json: the meta file is not valid JSON"):
        RawDetectionDataset(ds)

    ds = _copy(synth_ds, tmp_path / "b")
    meta = _meta(ds, "000003")
    meta["raw_file"] = "../a/raw/000003.dng"
    (ds / "meta" / "000003.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match="leaves the dataset folder"):
        RawDetectionDataset(ds)

    ds = _copy(synth_ds, tmp_path / "c")
    (ds / "meta" / "000004.json").write_text(
        (ds / "meta" / "000004.json").read_text().replace('"f_number": ', '"f_number": NaN, "x": '))
    with pytest.raises(InputError, match=r"000004\.json: the meta file is not valid JSON"):
        RawDetectionDataset(ds)

    ds = _copy(synth_ds, tmp_path / "d")
    for p in (ds / "rgb").glob("*.png"):
        p.unlink()
    assert len(RawDetectionDataset(ds, "packed")) == 8  # raw representations do not need rgb/
    with pytest.raises(InputError, match=r"no such RGB rendition"):
        RawDetectionDataset(ds, "rgb")

    ds = _copy(synth_ds, tmp_path / "e")
    (ds / "raw" / "000005.dng").write_bytes(b"truncated")
    d = RawDetectionDataset(ds)
    with pytest.raises(InputError, match=r"raw/000005\.dng: not a readable DNG"):
        d[d.ids.index("000005")]


def test_camera_fill_policy(synth_ds, tmp_path):
    ds = _copy(synth_ds, tmp_path / "f")
    meta = _meta(ds, "000001")
    meta["camera"]["iso"] = None
    meta["camera"]["exposure_time_s"] = -0.01
    (ds / "meta" / "000001.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match=r"000001\.json: iso is None"):
        RawDetectionDataset(ds)
    d = RawDetectionDataset(ds, fill_policy="median")
    others = [_meta(ds, i)["camera"] for i in d.ids if i != "000001"]
    k = d.ids.index("000001")
    assert d.camera_vectors()[k, 0] == np.median([c["iso"] for c in others])
    assert d.camera_vectors()[k, 1] == np.median([c["exposure_time_s"] for c in others])
    assert d.camera_fill["iso"] == d.camera_vectors()[k, 0]
    # an explicit fill (e.g. the training split's medians saved with a model) wins
    d2 = RawDetectionDataset(ds, fill_policy="median", camera_fill={"iso": 123.0})
    assert d2.camera_vectors()[k, 0] == 123.0
    # stats count the missing values instead of filling them
    from detector.data.stats import dataset_stats

    st = dataset_stats(ds)
    assert st["camera"]["iso"]["missing"] == 1 and st["camera"]["iso"]["count"] == 7
    assert st["camera"]["exposure_time_s"]["missing"] == 1


def test_camera_stats_from_dataset(synth_ds):
    train = RawDetectionDataset(synth_ds, split="train")
    stats = CameraStats.fit(train.camera_vectors())
    raw = train.camera_vectors()
    z = stats.normalise(raw)
    assert raw.shape[1] == 4 and (raw.std(axis=0) > 0).all()  # all four settings vary here
    np.testing.assert_allclose(z.mean(axis=0), 0, atol=1e-9)
    np.testing.assert_allclose(z.std(axis=0), 1, rtol=1e-6)  # every column standardised
    assert CameraStats.from_dict(json.loads(json.dumps(stats.to_dict()))) == stats


def test_phase_preserving_flip_in_dataset(synth_ds):
    plain = RawDetectionDataset(synth_ds, "mosaic")
    flipped = RawDetectionDataset(synth_ds, "mosaic", transforms=Compose([RandomHorizontalFlip(1.0)]))
    img, tgt, _ = plain[2]
    fimg, ftgt, _ = flipped[2]
    W = img.shape[-1]
    # whole 2 x 2 cells mirrored: each plane of the packed image is mirrored
    assert torch.equal(pack_rggb(fimg[0]), pack_rggb(img[0]).flip(-1))
    exp = tgt["boxes"].clone()
    exp[:, 0], exp[:, 2] = W - tgt["boxes"][:, 2], W - tgt["boxes"][:, 0]
    assert torch.equal(ftgt["boxes"], exp) and torch.equal(ftgt["area"], tgt["area"])
    # random flips are reproducible per (seed, epoch, index), different across epochs
    rnd = RawDetectionDataset(synth_ds, "packed", transforms=Compose([RandomHorizontalFlip(0.5)]),
                              seed=7)
    first = [rnd[i][0] for i in range(len(rnd))]
    again = [rnd[i][0] for i in range(len(rnd))]
    assert all(torch.equal(a, b) for a, b in zip(first, again))
    draws = set()
    for epoch in range(4):
        rnd.set_epoch(epoch)
        draws.add(tuple(bool(torch.equal(rnd[i][0], RawDetectionDataset(synth_ds, "packed")[i][0]))
                        for i in range(len(rnd))))
    assert len(draws) > 1
    # a plain f(image, target) transform is called without the keywords
    calls = []

    def plain(image, target):
        calls.append(image.shape)
        return image * 0, target

    zero = RawDetectionDataset(synth_ds, "rgb", transforms=plain)[0][0]
    assert calls == [(3, 40, 60)] and float(zero.abs().sum()) == 0.0


def test_parse_data_spec():
    assert parse_data_spec("synth:datasets/bench#train@0.3") == DataSpec(
        "synth", Path("datasets/bench"), "train", 0.3)
    assert parse_data_spec("datasets/demo") == DataSpec(None, Path("datasets/demo"), None, 1.0)
    assert parse_data_spec("pascalraw:/data/p@2") == DataSpec("pascalraw", Path("/data/p"), None, 2.0)
    assert parse_data_spec("d#test") == DataSpec(None, Path("d"), "test", 1.0)
    for bad, match in [("kitti:x", "unknown kind"), ("x@-1", "positive"), ("x@abc", "not a number"),
                       ("synth:", "no path"), ("x#../y", "must match"), ("", "empty"),
                       ("x@nan", "positive")]:
        with pytest.raises(InputError, match=match):
            parse_data_spec(bad)


def test_mix_by_weights(synth_ds, real_ds):
    ds, weights, mix = build_dataset([f"synth:{synth_ds}#train@0.3", f"{real_ds}@0.7"], "packed")
    n_synth = len((synth_ds / "splits" / "train.txt").read_text().split())
    assert len(ds) == n_synth + 5 and weights.shape == (len(ds),)
    assert weights.dtype == torch.float64
    assert float(weights[:n_synth].sum()) == pytest.approx(0.3)
    assert float(weights[n_synth:].sum()) == pytest.approx(0.7)
    json.dumps(mix)  # JSON-able record for the run
    assert [d["source"] for d in mix["datasets"]] == ["synth", "pascalraw"]
    assert [d["probability"] for d in mix["datasets"]] == pytest.approx([0.3, 0.7])
    assert [d["count"] for d in mix["datasets"]] == [n_synth, 5]
    assert ds.camera_vectors().shape == (len(ds), 4)
    assert ds.meta(n_synth)["source"] == "pascalraw" and ds.image_size(0) == (20, 30)
    # the sampler draws each dataset with its weight
    g = torch.Generator().manual_seed(0)
    idx = torch.tensor(list(WeightedRandomSampler(weights, 4000, replacement=True, generator=g)))
    share = float((idx >= n_synth).double().mean())
    assert abs(share - 0.7) < 0.03
    images, targets, cams = collate([ds[i] for i in (0, n_synth)])
    assert images[0].shape == images[1].shape == (4, 20, 30) and cams.shape == (2, 4)
    # one spec: no weights
    single, w1, mix1 = build_dataset([str(real_ds)], "rgb")
    assert w1 is None and len(single) == 5 and mix1["datasets"][0]["probability"] == 1.0
    with pytest.raises(InputError, match="says 'synth'"):
        build_dataset([f"synth:{real_ds}"], "mosaic")


def test_stats_command(real_ds, tmp_path, capsys):
    rc = detector_main(["stats", str(real_ds), "--out", str(tmp_path), "--json"])
    assert rc == 0
    stats = json.loads(capsys.readouterr().out)
    assert json.loads((tmp_path / "stats.json").read_text()) == stats
    assert (tmp_path / "stats.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    coco = json.loads((real_ds / "coco.json").read_text())
    per_class = {"car": 0, "person": 0, "bicycle": 0}
    names = {1: "car", 2: "person", 3: "bicycle"}
    small = 0
    for a in coco["annotations"]:
        per_class[names[a["category_id"]]] += 1
        small += a["area"] < 32 ** 2
    assert stats["objects"]["per_class"] == per_class and stats["images"] == 5
    assert stats["box_sizes"]["total"]["small"] == small
    isos = [_meta(real_ds, i)["camera"]["iso"] for i in json.loads(
        (real_ds / "manifest.json").read_text())["ids"]]
    assert stats["camera"]["iso"]["count"] == 5 and sum(stats["camera"]["iso"]["counts"]) == 5
    assert stats["camera"]["iso"]["min"] == min(isos) and stats["camera"]["iso"]["max"] == max(isos)
    assert detector_main(["stats", str(tmp_path / "none")]) == 2


def test_dng_reader_paths(tmp_path, realraw):
    from detector.data.dataset import read_raw_array
    from synth.sensor.dng import write_dng

    m = np.random.default_rng(0).integers(0, 4096, (40, 60)).astype(np.uint16)
    p = write_dng(tmp_path / "a.dng", m, iso=100, exposure_time_s=0.01, f_number=4,
                  focal_length_mm=35)
    assert np.array_equal(read_raw_array(p), m)  # tifffile path, same as LibRaw's
    with rawpy.imread(str(p)) as raw:
        assert np.array_equal(raw.raw_image_visible, m)
    g = write_dng(tmp_path / "g.dng", m, cfa_pattern="GRBG", iso=100, exposure_time_s=0.01,
                  f_number=4, focal_length_mm=35)
    with pytest.raises(InputError, match="stored mosaic is GRBG"):
        read_raw_array(g)
    # a camera DNG (raw data in a sub-IFD) goes through LibRaw: its visible area
    assert read_raw_array(realraw / "canon-350d.dng").shape == (2314, 3474)
