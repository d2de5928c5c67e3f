"""Prediction: PNG + JSON per input, raw files down-sampled like prepare, kind mismatches."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from detector.checkpoint import save_checkpoint
from detector.cli import main
from detector.data.camera import CameraStats
from detector.engine.predict import check_input_kind, fit_crop
from detector.errors import InputError
from detector.model import build_model

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SMALL = dict(backbone="resnet18", box_head_width=64, box_score_thresh=0.0)


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory):
    root = tmp_path_factory.mktemp("ckpt")
    out = {}
    for kind, rep in (("raw-cam", "mosaic"), ("raw", "packed"), ("rgb", "rgb")):
        torch.manual_seed(0)
        model = build_model(kind, representation=rep,
                            camera_stats=CameraStats.identity() if kind == "raw-cam" else None,
                            **SMALL)
        out[kind] = save_checkpoint(root / f"{kind}.pt", model)
    return out


@pytest.fixture(scope="module")
def full_size_dng(tmp_path_factory):
    """A 'full-size' RGGB raw file whose paper crop + 10x down-sampling gives 40 x 60."""
    from synth.sensor.dng import write_dng

    rng = np.random.default_rng(0)
    mosaic = rng.integers(200, 3000, (412, 634)).astype(np.uint16)
    mosaic[100:300, 200:400] = 3900
    return write_dng(tmp_path_factory.mktemp("raw") / "frame.dng", mosaic, black_level=64,
                     white_level=4095, iso=800, exposure_time_s=1 / 100, f_number=5.6,
                     focal_length_mm=35, make="rawsight", model="test")


def test_predict_raw_file_writes_png_and_json(checkpoints, full_size_dng, tmp_path, capsys):
    out = tmp_path / "pred"
    rc = main(["predict", "--checkpoint", str(checkpoints["raw-cam"]), str(full_size_dng),
               "--out", str(out), "--score-thresh", "0", "--quiet"])
    assert rc == 0, capsys.readouterr().err
    record = json.loads((out / "frame_dng.json").read_text())
    assert record["image_size"] == [40, 60]  # (412 - 12) / 10 x (634 - 34) / 10
    assert record["camera"] == {"iso": 800.0, "exposure_time_s": pytest.approx(0.01),
                                "f_number": 5.6, "focal_length_mm": 35.0}
    assert record["info"]["factor"] == 10 and record["info"]["crop"] == [6, 6, 16, 18]
    assert record["model"] == "raw-cam" and len(record["detections"]) > 0
    for d in record["detections"]:
        x1, y1, x2, y2 = d["box"]
        assert 0 <= x1 <= x2 <= 60 and 0 <= y1 <= y2 <= 40
        assert d["label"] in ("car", "person", "bicycle") and 0 <= d["score"] <= 1
    png = (out / "frame_dng.png").read_bytes()
    assert png.startswith(PNG_MAGIC)
    from PIL import Image

    with Image.open(out / "frame_dng.png") as im:
        assert im.width >= 600 and im.width % 60 == 0  # upscaled for reading, same aspect
    assert "1 inputs failed" not in capsys.readouterr().out


def test_predict_on_a_canonical_dataset_and_packed_boxes(checkpoints, tmp_path):
    from fixtures_canonical import make_canonical_dataset

    root = make_canonical_dataset(tmp_path / "ds", n=4, size=(64, 96), seed=3)
    out = tmp_path / "pred"
    assert main(["predict", "--checkpoint", str(checkpoints["raw"]), f"{root}#test",
                 "--out", str(out), "--score-thresh", "0", "--quiet"]) == 0
    record = json.loads((out / "000003.json").read_text())
    assert record["representation"] == "packed"
    assert record["image_size"] == [64, 96]  # mosaic pixels, though the model saw 32 x 48
    boxes = np.array([d["box"] for d in record["detections"]]).reshape(-1, 4)
    # the model's boxes on the packed 32 x 48 input, in mosaic pixels (x 2)
    from detector.checkpoint import load_checkpoint, model_from_checkpoint
    from detector.engine.predict import dataset_items

    model = model_from_checkpoint(load_checkpoint(checkpoints["raw"]), device="cpu")
    item = next(i for i in dataset_items(f"{root}#test", "packed") if i.name == "000003")
    assert tuple(item.image.shape[-2:]) == (32, 48)
    with torch.no_grad():
        expected = model.detect([item.image], None)[0]["boxes"].numpy() * 2
    assert len(boxes) == len(expected) > 0
    np.testing.assert_allclose(boxes, expected, atol=0.006)  # the JSON rounds to 0.01
    assert (out / "000003.png").read_bytes().startswith(PNG_MAGIC)
    summary = json.loads((out / "predictions.json").read_text())
    assert len(summary["written"]) == 1 and summary["failed"] == {}


def test_input_kind_mismatch_is_a_clear_error(checkpoints, full_size_dng, tmp_path, capsys):
    rc = main(["predict", "--checkpoint", str(checkpoints["rgb"]), str(full_size_dng),
               "--out", str(tmp_path / "p"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "frame.dng: a raw file, but the checkpoint's model is an RGB model" in err
    assert "Traceback" not in err
    png = tmp_path / "photo.png"
    from PIL import Image

    Image.fromarray(np.zeros((32, 48, 3), np.uint8)).save(png)
    with pytest.raises(InputError, match="an RGB image, but the checkpoint's model is a raw"):
        check_input_kind(str(png), "raw")
    assert check_input_kind(str(png), "rgb") == "rgb"
    rc = main(["predict", "--checkpoint", str(checkpoints["rgb"]), str(png),
               "--out", str(tmp_path / "q"), "--quiet"])
    assert rc == 0 and (tmp_path / "q" / "photo_png.png").is_file()
    with pytest.raises(InputError, match="no such file"):
        check_input_kind(str(tmp_path / "missing.nef"), "raw")


def test_crop_fits_any_sensor():
    assert fit_crop((4012, 6034), 10, (6, 6, 16, 18)) == (6, 6, 16, 18)
    for shape in ((2314, 3474), (1000, 1501), (3000, 4000)):
        top, bottom, left, right = fit_crop(shape, 10, (6, 6, 16, 18))
        assert top % 2 == 0 and left % 2 == 0
        assert (shape[0] - top - bottom) % 20 == 0 and (shape[1] - left - right) % 20 == 0
