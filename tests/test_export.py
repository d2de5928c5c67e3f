"""ONNX export: every kind exports with named inputs and dynamic image size, and
onnxruntime finds the same boxes as PyTorch on the generator fixture."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from detector.checkpoint import model_from_checkpoint, save_checkpoint
from detector.cli import main
from detector.data.camera import CameraStats
from detector.model import build_model

ort = pytest.importorskip("onnxruntime")

from detector.engine.export import (  # noqa: E402
    compare_detections,
    export_onnx,
    onnx_session,
    run_onnx,
)

ROOT = Path(__file__).resolve().parents[1]
SYNTH8 = ROOT / "datasets" / "fixtures" / "synth8"
TINY = dict(backbone="resnet18", fpn_channels=64, box_head_width=64, box_score_thresh=0.0,
            rpn_pre_nms_top_n_test=200, rpn_post_nms_top_n_test=100)


def _checkpoint(tmp_path, kind, representation=None, **kw):
    from detector.data.spec import build_dataset

    rep = representation or ("rgb" if kind == "rgb" else "mosaic")
    ds, _, _ = build_dataset([str(SYNTH8)], rep)
    stats = CameraStats.fit(ds.camera_vectors()) if kind == "raw-cam" else None
    torch.manual_seed(0)
    model = build_model(kind, representation=representation, camera_stats=stats, **TINY, **kw)
    if model.uses_camera:  # a camera branch that is not the identity
        with torch.no_grad():
            for p in model.frcnn.backbone.encoder.parameters():
                p.add_(0.3 * torch.randn_like(p))
    path = save_checkpoint(tmp_path / f"{kind}-{rep}.pt", model)
    return path, ds


@pytest.mark.parametrize("kind,representation,kw", [
    ("rgb", None, {}),
    ("raw", None, {"input_transform": "sqrt"}),
    ("raw", None, {"input_level_percentile": 99.0}),  # a per-image sort at a dynamic size
    ("raw-cam", None, {}),
    ("raw-cam", "packed", {}),
])
def test_onnxruntime_finds_the_same_boxes_as_pytorch_on_the_fixture(tmp_path, kind,
                                                                     representation, kw):
    path, ds = _checkpoint(tmp_path, kind, representation, **kw)
    model = model_from_checkpoint(path)
    info = export_onnx(model, tmp_path / "m.onnx", height=96, width=128)
    session = onnx_session(info["path"])
    names = [i.name for i in session.get_inputs()]
    assert names == (["image", "cameras"] if kind == "raw-cam" else ["image"])
    assert [o.name for o in session.get_outputs()] == ["boxes", "labels", "scores"]
    assert session.get_inputs()[0].shape[1:] == ["height", "width"]
    for i in (0, 3):
        image, _, camera = ds[i]
        # the fixture frame, and a crop of it: the image size is a dynamic axis
        for x in (image, image[:, : image.shape[1] * 3 // 4 // 16 * 16, :]):
            cams = camera[None] if kind == "raw-cam" else None
            want = {k: v.numpy() for k, v in model.detect([x], cams)[0].items()}
            got = run_onnx(session, x.numpy(), None if cams is None else cams.numpy())
            assert len(want["scores"]) > 10
            cmp = compare_detections(want, got)
            assert cmp["ok"], cmp
            np.testing.assert_allclose(np.sort(got["scores"]), np.sort(want["scores"]),
                                       atol=1e-4)


def test_raw_cam_onnx_output_depends_on_the_camera_input(tmp_path):
    path, ds = _checkpoint(tmp_path, "raw-cam")
    session = onnx_session(export_onnx(model_from_checkpoint(path), tmp_path / "m.onnx",
                                       height=96, width=128)["path"])
    image, _, camera = ds[0]
    a = run_onnx(session, image.numpy(), camera.numpy())
    b = run_onnx(session, image.numpy(), (camera * torch.tensor([8.0, 0.1, 2.0, 1.5])).numpy())
    assert not np.array_equal(a["scores"], b["scores"])


def test_export_command_writes_and_checks(tmp_path, capsys):
    path, _ = _checkpoint(tmp_path, "raw-cam")
    out = tmp_path / "deploy" / "model.onnx"
    assert main(["export", "--checkpoint", str(path), "--onnx", str(out), "--height", "96",
                 "--width", "128", "--check"]) == 0
    text = capsys.readouterr().out
    assert out.is_file() and "inputs image, cameras" in text and "100% of boxes matched" in text
    assert not list(out.parent.glob(".*.tmp"))
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    assert main(["export", "--checkpoint", str(bad), "--onnx", str(tmp_path / "x.onnx")]) == 2
    assert "bad.pt" in capsys.readouterr().err
