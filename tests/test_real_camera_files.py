"""Real camera files: no EXIF camera settings (``--camera``, ``--fill-policy median``) and
mosaics with no margin in any CFA phase, through predict, evaluate, prepare, inspect and the
ONNX path."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import tifffile
import torch

from detector.checkpoint import save_checkpoint
from detector.cli import main
from detector.data.bayer import PATTERNS, downsample_bayer
from detector.data.camera import CameraStats, parse_camera_option, resolve_camera
from detector.errors import InputError
from detector.model import build_model

SMALL = dict(backbone="resnet18", box_head_width=64, box_score_thresh=0.0)
#: the training data the checkpoint's camera statistics come from (medians 400, 1/100, 4, 35)
TRAIN_CAMERAS = np.array([[100, 1 / 400, 2.8, 24], [400, 1 / 100, 4.0, 35],
                          [1600, 1 / 25, 8.0, 50]], dtype=np.float64)
CFA_CODES = {"R": 0, "G": 1, "B": 2}


def write_plain_dng(path: Path, mosaic: np.ndarray, pattern: str) -> Path:
    """A DNG as raw-video and industrial cameras write it: CFA data, levels, no EXIF
    camera settings and no margin (tifffile, not the project's writer)."""
    tifffile.imwrite(path, mosaic.astype(np.uint16), photometric=32803, metadata=None,
                     extratags=[(271, "s", 0, "RaspberryPi", True), (272, "s", 0, "test", True),
                                (33421, "H", 2, (2, 2), True),
                                (33422, "B", 4, bytes(CFA_CODES[c] for c in pattern), True),
                                (50706, "B", 4, (1, 4, 0, 0), True),
                                (50714, "H", 1, (64,), True), (50717, "H", 1, (4095,), True),
                                (50721, "2i", 9, (1, 1, 0, 1, 0, 1, 0, 1, 1, 1, 0, 1,
                                                  0, 1, 0, 1, 1, 1), True)])
    return path


@pytest.fixture(scope="module")
def raw_cam_checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    model = build_model("raw-cam", representation="mosaic",
                        camera_stats=CameraStats.fit(TRAIN_CAMERAS), **SMALL)
    with torch.no_grad():  # the gate starts at 1; open it so the settings change the output
        for name, p in model.named_parameters():
            if name.endswith("alpha"):
                p.normal_(0.0, 0.5, generator=torch.Generator().manual_seed(1))
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "raw-cam.pt", model)


def _mosaic(shape, seed=0):
    rng = np.random.default_rng(seed)
    m = rng.integers(200, 3000, shape).astype(np.uint16)
    m[shape[0] // 4: shape[0] // 2, shape[1] // 4: shape[1] // 2] = 3900
    return m


def _predict(ckpt, path, out, *extra):
    rc = main(["predict", "--checkpoint", str(ckpt), str(path), "--out", str(out), "--quiet",
               "--score-thresh", "0", *extra])
    record = None
    js = out / f"{Path(path).name.replace('.', '_')}.json"
    if js.is_file():
        record = json.loads(js.read_text())
    return rc, record


# -- camera settings -------------------------------------------------------------------------

def test_camera_option_and_sources():
    assert parse_camera_option("iso=800, exposure_time_s=1/60,f_number=2.8,focal_length_mm=35") \
        == {"iso": 800.0, "exposure_time_s": pytest.approx(1 / 60), "f_number": 2.8,
            "focal_length_mm": 35.0}
    for bad, why in (("iso=-1", "positive finite"), ("iso", "KEY=VALUE"),
                     ("iso=1,iso=2", "twice"), ("speed=1", "unknown setting")):
        with pytest.raises(InputError, match=why):
            parse_camera_option(bad)
    values, sources = resolve_camera({"iso": 200, "exposure_time_s": 0.0, "f_number": None},
                                     {"iso": 800}, {"exposure_time_s": 0.01, "f_number": 4.0,
                                                    "focal_length_mm": 35.0})
    assert values == {"iso": 800.0, "exposure_time_s": 0.01, "f_number": 4.0,
                      "focal_length_mm": 35.0}
    assert sources == {"iso": "--camera", "exposure_time_s": "fill", "f_number": "fill",
                       "focal_length_mm": "fill"}
    with pytest.raises(InputError, match="f.dng: no f_number.*--camera f_number=VALUE"):
        resolve_camera({"iso": 100, "exposure_time_s": 0.01, "focal_length_mm": 20}, where="f.dng")
    stats = CameraStats.fit(TRAIN_CAMERAS)
    assert stats.fill_values()[0] == {"iso": 400.0, "exposure_time_s": 0.01, "f_number": 4.0,
                                      "focal_length_mm": 35.0}
    assert CameraStats.from_dict(stats.to_dict()) == stats
    old = {k: v for k, v in stats.to_dict().items() if k != "median"}  # older checkpoints
    fill, what = CameraStats.from_dict(old).fill_values()
    assert "geometric mean" in what and fill["iso"] == pytest.approx(400.0)


def test_predict_without_exif_needs_camera_or_fill(raw_cam_checkpoint, tmp_path, capsys):
    from synth.sensor.dng import write_dng

    mosaic = _mosaic((412, 634))
    plain = write_plain_dng(tmp_path / "plain.dng", mosaic, "RGGB")
    rc, record = _predict(raw_cam_checkpoint, plain, tmp_path / "refused")
    err = capsys.readouterr().err
    assert rc == 2 and record is None
    assert "no iso in the file" in err and "--camera iso=VALUE" in err
    assert "--fill-policy median" in err and "choose a fill policy" not in err

    given = "iso=800,exposure_time_s=1/60,f_number=2.8,focal_length_mm=35"
    rc, by_option = _predict(raw_cam_checkpoint, plain, tmp_path / "given", "--camera", given)
    assert rc == 0
    assert by_option["camera_source"] == dict.fromkeys(by_option["camera"], "--camera")
    assert by_option["camera"]["exposure_time_s"] == pytest.approx(1 / 60)
    assert by_option["camera_fill"] is None
    assert "ISO 800 (--camera)" in by_option["caption"] and "f/2.8 (--camera)" in by_option["caption"]
    # the same mosaic with those settings in its EXIF gives the same detections
    exif = write_dng(tmp_path / "exif.dng", mosaic, black_level=64, white_level=4095, iso=800,
                     exposure_time_s=1 / 60, f_number=2.8, focal_length_mm=35)
    rc, from_file = _predict(raw_cam_checkpoint, exif, tmp_path / "exif")
    assert rc == 0 and from_file["camera_source"] == dict.fromkeys(from_file["camera"], "file")
    assert by_option["detections"] == from_file["detections"] and by_option["detections"]

    rc, filled = _predict(raw_cam_checkpoint, plain, tmp_path / "filled", "--camera", "iso=800",
                          "--fill-policy", "median")
    assert rc == 0
    assert filled["camera_source"] == {"iso": "--camera", "exposure_time_s": "fill",
                                       "f_number": "fill", "focal_length_mm": "fill"}
    assert filled["camera"] == {"iso": 800.0, "exposure_time_s": pytest.approx(0.01),
                                "f_number": 4.0, "focal_length_mm": 35.0}
    assert filled["camera_fill"]["from"] == "the training data median"
    assert "1/100 s (fill)" in filled["caption"] and "ISO 800 (--camera)" in filled["caption"]
    # the fill changes what the camera branch sees, so the detections depend on it
    assert filled["detections"] != by_option["detections"]
    # --camera replaces a value the file has, and says so
    rc, replaced = _predict(raw_cam_checkpoint, exif, tmp_path / "replaced", "--camera",
                            "iso=3200")
    assert replaced["camera"]["iso"] == 3200.0 and replaced["camera_source"]["iso"] == "--camera"
    assert replaced["camera_source"]["f_number"] == "file"
    assert replaced["camera_in_file"]["iso"] == 800.0


def test_evaluate_with_camera_and_fill(raw_cam_checkpoint, tmp_path, capsys):
    from fixtures_canonical import make_canonical_dataset

    from rawsight_format.jsonio import read_json, write_json

    data = make_canonical_dataset(tmp_path / "ds", n=4, size=(40, 60))
    for meta in sorted((data / "meta").glob("*.json"))[:2]:  # two items lose their settings
        m = read_json(meta, "meta")
        m["camera"] = {"iso": None, "exposure_time_s": None, "f_number": None,
                       "focal_length_mm": m["camera"]["focal_length_mm"]}
        write_json(meta, m)
    base = ["evaluate", "--checkpoint", str(raw_cam_checkpoint), "--data", str(data), "--quiet"]
    assert main([*base, "--out", str(tmp_path / "e0")]) == 2
    assert "--camera iso=VALUE" in capsys.readouterr().err
    assert main([*base, "--out", str(tmp_path / "e1"), "--fill-policy", "median",
                 "--camera", "f_number=5.6"]) == 0
    assert "iso 2 from file, 2 from fill" in capsys.readouterr().out
    metrics = json.loads((tmp_path / "e1" / "metrics.json").read_text())
    assert metrics["camera_source"] == {"iso": {"file": 2, "fill": 2},
                                        "exposure_time_s": {"file": 2, "fill": 2},
                                        "f_number": {"--camera": 4},
                                        "focal_length_mm": {"file": 4}}
    assert metrics["camera_fill"]["values"]["iso"] == 400.0  # the checkpoint's, not the data's
    assert metrics["camera_given"] == {"f_number": 5.6}


def test_onnx_path_fills_as_predict_does(raw_cam_checkpoint, tmp_path):
    pytest.importorskip("onnxruntime")
    from detector.checkpoint import model_from_checkpoint
    from detector.engine.export import export_onnx, onnx_camera_fill, onnx_cameras, onnx_session

    model = model_from_checkpoint(raw_cam_checkpoint)
    session = onnx_session(export_onnx(model, tmp_path / "m.onnx", height=64, width=96)["path"])
    fill, what = onnx_camera_fill(session)
    assert fill == model.camera_stats.fill_values()[0] and what == "the training data median"
    vec, values, sources = onnx_cameras(session, {"iso": None}, {"f_number": 2.8}, "median")
    assert vec.shape == (1, 4) and vec.dtype == np.float32
    np.testing.assert_allclose(vec[0], [400.0, 0.01, 2.8, 35.0], rtol=1e-6)
    assert sources == {"iso": "fill", "exposure_time_s": "fill", "f_number": "--camera",
                       "focal_length_mm": "fill"}
    with pytest.raises(InputError, match="no iso"):
        onnx_cameras(session, {}, None, "error")


# -- zero margins, every CFA phase -----------------------------------------------------------

@pytest.mark.parametrize("pattern", PATTERNS)
def test_predict_zero_margin_mosaic_any_phase(raw_cam_checkpoint, tmp_path, pattern):
    dr, dc = divmod(pattern.index("R"), 2)
    mosaic = _mosaic((48, 64), seed=PATTERNS.index(pattern))
    path = write_plain_dng(tmp_path / f"{pattern}.dng", mosaic, pattern)
    cam = ["--camera", "iso=800,exposure_time_s=1/60,f_number=2.8,focal_length_mm=35"]
    rc, record = _predict(raw_cam_checkpoint, path, tmp_path / "f1", "--factor", "1", *cam)
    assert rc == 0
    assert record["info"]["crop"] == [dr, dr, dc, dc]  # first and last row / column dropped
    assert record["image_size"] == [48 - 2 * dr, 64 - 2 * dc]
    assert record["info"]["source_cfa_pattern"] == pattern
    # the default --factor 10 on a 480 x 640 sensor with no margin (as PiDNG writes it)
    big = write_plain_dng(tmp_path / f"{pattern}-640.dng", _mosaic((480, 640)), pattern)
    rc, record = _predict(raw_cam_checkpoint, big, tmp_path / "f10", *cam)
    assert rc == 0, record
    top, bottom, left, right = record["info"]["crop"]
    assert (top % 2, left % 2) == (dr, dc)  # starts on red
    assert (480 - top - bottom) % 20 == 0 and (640 - left - right) % 20 == 0
    assert record["image_size"] == [(480 - top - bottom) // 10, (640 - left - right) // 10]
    assert record["image_size"] == [46 if dr else 48, 62 if dc else 64]


@pytest.mark.parametrize("pattern", PATTERNS)
def test_prepare_zero_margin_any_phase(tmp_path, pattern):
    """``detector prepare pascalraw --crop 0,0,0,0`` on a sensor with no margin: a phase
    that does not start on red loses its first and last row / column."""
    from synth.sensor.dng import write_dng

    from rawsight_format.voc import VocAnnotation, VocObject, voc_xml

    dr, dc = divmod(pattern.index("R"), 2)
    h, w = 40 + 2 * dr, 60 + 2 * dc  # multiples of 2 x factor once the shift is taken
    mosaic = _mosaic((h, w), seed=3)
    root = tmp_path / "tree"
    write_dng(root / "original" / "raw" / "2014_000001.nef", mosaic, cfa_pattern=pattern,
              black_level=64, white_level=4095, iso=400, exposure_time_s=0.01, f_number=4,
              focal_length_mm=35)
    (root / "annotations").mkdir(parents=True)
    ann = VocAnnotation("2014_000001.png", 30, 20, 3,
                        [VocObject("car", (2.0, 2.0, 12.0, 10.0))])
    (root / "annotations" / "2014_000001.xml").write_bytes(voc_xml(ann))
    out = tmp_path / "out"
    rc = main(["prepare", "pascalraw", "--root", str(root), "--out", str(out), "--factor", "2",
               "--crop", "0", "0", "0", "0", "--no-progress"])
    assert rc == 0
    meta = json.loads((out / "meta" / "2014_000001.json").read_text())
    assert meta["raw_source"]["crop"] == [dr, dr, dc, dc]
    got = np.load(out / "raw" / "2014_000001.npy")
    rggb = mosaic[dr:h - dr, dc:w - dc]  # by hand: the crop starts on red
    np.testing.assert_allclose(got, downsample_bayer(rggb, "RGGB", 2, (0, 0, 0, 0)) - 64,
                               rtol=1e-6)
    assert got.shape == (20, 30)


@pytest.mark.parametrize("pattern", PATTERNS)
def test_inspect_zero_margin_without_exif(tmp_path, pattern, capsys):
    path = write_plain_dng(tmp_path / f"{pattern}.dng", _mosaic((480, 640)), pattern)
    rc = main(["inspect", "--json", str(path)])
    captured = capsys.readouterr()
    (record,) = json.loads(captured.out)
    assert rc == 2 and record["cfa_pattern"] == pattern and record["decodable"]
    assert "--camera" in captured.err
    dr, dc = divmod(pattern.index("R"), 2)
    assert record["predict"]["size"] == [46 if dr else 48, 62 if dc else 64]
    assert (record["predict"]["crop"][0] % 2, record["predict"]["crop"][2] % 2) == (dr, dc)
    main(["inspect", str(path)])
    assert pattern in capsys.readouterr().out  # listed, not dropped from the table
