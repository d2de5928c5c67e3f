"""Models: every kind builds and runs; raw stems; no resampling; the camera branch."""

from __future__ import annotations

import pytest
import torch

from detector.data.camera import CameraStats
from detector.errors import InputError
from detector.model import ModelConfig, build_model

SMALL = dict(box_batch_size_per_image=32, box_head_width=128, rpn_batch_size_per_image=64,
             rpn_pre_nms_top_n_train=256, rpn_post_nms_top_n_train=128,
             rpn_pre_nms_top_n_test=200, rpn_post_nms_top_n_test=100)
CAMERAS = torch.tensor([[100.0, 1 / 1000, 2.8, 18.0], [3200.0, 1 / 15, 11.0, 55.0]])
STATS = CameraStats.fit(CAMERAS.double().numpy())


def _batch(channels: int, sizes=((64, 96), (80, 64))):
    g = torch.Generator().manual_seed(0)
    images = [torch.rand(channels, h, w, generator=g) for h, w in sizes]
    targets = [{"boxes": torch.tensor([[8.0, 10.0, 40.0, 30.0], [50.0, 20.0, 60.0, 50.0]]),
                "labels": torch.tensor([1, 2])},
               {"boxes": torch.zeros((0, 4)), "labels": torch.zeros((0,), dtype=torch.int64)}]
    return images, targets


def _build(kind, seed=0, **kw):
    torch.manual_seed(seed)
    opts = dict(SMALL)
    opts.update(kw)
    return build_model(kind, backbone=opts.pop("backbone", "resnet18"),
                       camera_stats=STATS if kind == "raw-cam" else None, **opts)


@pytest.mark.parametrize("kind,representation,backbone", [
    ("rgb", None, "resnet18"),
    ("raw", "mosaic", "resnet18"),
    ("raw", "packed", "resnet18"),
    ("raw-cam", "mosaic", "resnet18"),
    ("raw-cam", "mosaic", "mobilenet_v3"),
])
def test_every_kind_trains_and_detects_on_a_mixed_camera_batch(kind, representation, backbone):
    model = _build(kind, representation=representation, backbone=backbone)
    channels = {"rgb": 3, "mosaic": 1, "packed": 4}[model.representation]
    assert model.in_channels == channels
    images, targets = _batch(channels)
    model.train()
    losses = model.compute_losses(images, CAMERAS, targets)
    assert set(losses) == {"loss_classifier", "loss_box_reg", "loss_objectness",
                           "loss_rpn_box_reg"}
    assert all(torch.isfinite(v) and v.ndim == 0 for v in losses.values())
    sum(losses.values()).backward()
    dets = model.detect(images, CAMERAS)
    assert model.training  # detect() restores the mode
    assert isinstance(dets, list) and len(dets) == 2
    for d, img in zip(dets, images):
        assert set(d) == {"boxes", "labels", "scores"}
        assert d["boxes"].shape[1] == 4 and len(d["labels"]) == len(d["scores"])
        if len(d["boxes"]):
            assert float(d["boxes"][:, 2].max()) <= img.shape[-1] + 1e-3
            assert float(d["boxes"][:, 3].max()) <= img.shape[-2] + 1e-3
            assert set(d["labels"].tolist()) <= {1, 2, 3}


def test_stem_takes_raw_channels_directly_and_stays_trainable():
    mosaic = _build("raw", trainable_layers=0)
    conv1 = mosaic.frcnn.backbone.inner.body.conv1
    assert conv1.in_channels == 1
    assert conv1.weight.requires_grad, "the raw stem must train (new input domain)"
    assert not mosaic.frcnn.backbone.inner.body.layer1[0].conv1.weight.requires_grad
    assert _build("raw", representation="packed").frcnn.backbone.inner.body.conv1.in_channels == 4
    rep = _build("raw", stem="replicate")
    assert rep.frcnn.backbone.inner.body.conv1.in_channels == 3 and rep.in_channels == 1
    rep.eval()
    assert len(rep.detect([torch.rand(1, 64, 64)])) == 1
    mob = _build("raw", backbone="mobilenet_v3")
    assert mob.frcnn.backbone.inner.body["0"][0].in_channels == 1


@pytest.mark.parametrize("size", [(400, 600), (64, 96)])
def test_raw_frames_are_never_resampled(size):
    model = _build("raw-cam")
    t = model.frcnn.transform
    img = torch.rand(1, *size)
    mean, std = model.config["image_mean"][0], model.config["image_std"][0]
    for training in (True, False):
        t.train(training)
        batch, _ = t([img], [{"boxes": torch.tensor([[0.0, 0.0, 10.0, 10.0]]),
                              "labels": torch.tensor([1])}])
        assert batch.image_sizes == [size]
        h, w = size
        assert torch.equal(batch.tensors[0, :, :h, :w], (img - mean) / std)
        assert (batch.tensors[0, :, h:, :] == 0).all() and (batch.tensors[0, :, :, w:] == 0).all()
        assert batch.tensors.shape[-2] % 32 == 0 and batch.tensors.shape[-1] % 32 == 0


def test_raw_models_refuse_resizing():
    with pytest.raises(ValueError, match="never resample"):
        ModelConfig(kind="raw", min_size=400, max_size=600)
    rgb = ModelConfig(kind="rgb", min_size=400, max_size=600)
    assert rgb.min_size == 400


def test_raw_cam_equals_raw_at_initialisation():
    raw = _build("raw", seed=3)
    cam = _build("raw-cam", seed=3)
    raw_sd, cam_sd = raw.state_dict(), cam.state_dict()
    shared = set(raw_sd)
    assert shared <= set(cam_sd)
    assert {k for k in cam_sd if k not in shared} == {k for k in cam_sd if ".encoder." in k}
    assert all(torch.equal(raw_sd[k], cam_sd[k]) for k in shared)
    images, _ = _batch(1)
    raw.eval()
    cam.eval()
    with torch.no_grad():
        x = torch.rand(2, 1, 64, 96)
        f_raw = raw.frcnn.backbone(x)
        f_cam = cam.frcnn.backbone(x, CAMERAS)
    assert list(f_raw) == list(f_cam) == ["0", "1", "2", "3", "pool"]
    assert all(torch.equal(f_raw[k], f_cam[k]) for k in f_raw)
    d_raw, d_cam = raw.detect(images), cam.detect(images, CAMERAS)
    for a, b in zip(d_raw, d_cam):
        assert all(torch.equal(a[k], b[k]) for k in ("boxes", "labels", "scores"))


@pytest.mark.parametrize("gate,attention", [("multiply", True), ("film", False)])
def test_raw_cam_output_depends_on_camera_after_training(gate, attention):
    model = _build("raw-cam", gate=gate, attention=attention)
    images, targets = _batch(1)
    opt = torch.optim.SGD([p for p in model.parameters() if p.requires_grad], lr=0.01,
                          momentum=0.9)
    x = torch.rand(1, 1, 64, 96)
    low, high = CAMERAS[:1], CAMERAS[1:]

    def features(cams):
        model.eval()
        with torch.no_grad():
            return model.frcnn.backbone(x, cams)

    before = features(low), features(high)
    assert all(torch.equal(before[0][k], before[1][k]) for k in before[0]), "identity at init"
    model.train()
    for _ in range(2):
        loss = sum(model.compute_losses(images, CAMERAS, targets).values())
        opt.zero_grad()
        loss.backward()
        opt.step()
    after = features(low), features(high)
    for k in after[0]:  # every level, 'pool' included, now depends on the settings
        assert not torch.allclose(after[0][k], after[1][k]), k
    model.frcnn.roi_heads.score_thresh = 0.0  # keep every detection: an empty list is
    # equal for both settings and would say nothing about the camera branch
    d_low = model.detect([x[0]], low)[0]
    d_high = model.detect([x[0]], high)[0]
    assert len(d_low["scores"]) and len(d_high["scores"])
    assert not (torch.equal(d_low["scores"], d_high["scores"])
                and torch.equal(d_low["boxes"], d_high["boxes"]))


def test_gate_multiplies_every_fpn_level_by_the_broadcast_vector():
    model = _build("raw-cam")
    enc = model.frcnn.backbone.encoder
    with torch.no_grad():
        enc.alpha.normal_()
    model.eval()
    x = torch.rand(2, 1, 64, 96)
    with torch.no_grad():
        plain = model.frcnn.backbone.inner(x)
        scale, shift = enc(CAMERAS)
        gated = model.frcnn.backbone(x, CAMERAS)
    assert shift is None and scale.shape == (2, 256)
    for k in plain:
        torch.testing.assert_close(gated[k], plain[k] * scale[:, :, None, None])


def test_camera_encoder_normalises_like_camera_stats():
    model = _build("raw-cam")
    enc = model.frcnn.backbone.encoder
    expect = torch.tensor(STATS.normalise(CAMERAS.double().numpy()), dtype=torch.float32)
    torch.testing.assert_close(enc.normalise(CAMERAS), expect)
    assert model.camera_stats == STATS
    with pytest.raises(ValueError, match="positive and finite"):
        enc(torch.tensor([[100.0, 0.0, 4.0, 35.0]]))


def test_bad_inputs_are_clear_errors():
    rgb = _build("rgb")
    with pytest.raises(ValueError, match="3-channel RGB.*1-channel raw mosaic"):
        rgb.detect([torch.rand(1, 64, 64)])
    cam = _build("raw-cam")
    with pytest.raises(ValueError, match="needs the camera settings"):
        cam.detect([torch.rand(1, 64, 64)])
    with pytest.raises(ValueError, match="cameras must be 1 x 4"):
        cam.detect([torch.rand(1, 64, 64)], CAMERAS)
    with pytest.raises(ValueError, match="representation"):
        ModelConfig(kind="raw", representation="rgb")
    with pytest.raises(ValueError, match="backbone"):
        ModelConfig(kind="raw", backbone="vgg16")


def test_backbone_weights_load_from_a_local_file(tmp_path):
    import torchvision

    torch.manual_seed(1)
    clf = torchvision.models.resnet18()
    path = tmp_path / "resnet18.pth"
    torch.save(clf.state_dict(), path)
    model = build_model("raw", backbone="resnet18", backbone_weights=path, **SMALL)
    body = model.frcnn.backbone.inner.body
    torch.testing.assert_close(body.conv1.weight, clf.conv1.weight.sum(1, keepdim=True))
    torch.testing.assert_close(body.layer3[0].conv1.weight, clf.layer3[0].conv1.weight)
    assert model.config["norm"] == "frozen" and model.config["pretrained_backbone"]
    assert body.conv1.weight.requires_grad and not body.layer1[0].conv1.weight.requires_grad
    packed = build_model("raw", backbone="resnet18", representation="packed",
                         backbone_weights=path, **SMALL)
    w = packed.frcnn.backbone.inner.body.conv1.weight
    torch.testing.assert_close(w[:, 1], clf.conv1.weight[:, 1] / 2)
    with pytest.raises(InputError, match="do not fit a resnet50 backbone"):
        build_model("raw", backbone="resnet50", backbone_weights=path)
    bad = tmp_path / "bad.pth"
    bad.write_bytes(b"not a torch file")
    with pytest.raises(InputError, match="not a readable PyTorch weights file"):
        build_model("raw", backbone="resnet18", backbone_weights=bad)
    with pytest.raises(InputError, match="not found"):
        build_model("raw", backbone="resnet18", backbone_weights=tmp_path / "missing.pth")


def test_channel_gate_gradients_match_autograd():
    from detector.model.backbone import channel_gate

    g = torch.Generator().manual_seed(0)
    f = torch.randn(2, 3, 4, 5, generator=g, dtype=torch.float64, requires_grad=True)
    scale = torch.randn(2, 3, generator=g, dtype=torch.float64, requires_grad=True)
    shift = torch.randn(2, 3, generator=g, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda a, b, c: channel_gate(a, b, c), (f, scale, shift))
    torch.testing.assert_close(channel_gate(f, scale), f * scale[:, :, None, None])


def test_sqrt_input_transform_is_applied_inside_the_model():
    """A raw model with input_transform='sqrt' sees sign(x) sqrt(|x|): the same output as a
    linear model fed the transformed image, and rgb models refuse it."""
    import torch

    from detector.model import ModelConfig, build_model

    kw = dict(backbone="resnet18", representation="packed", fpn_channels=32, box_head_width=32,
              box_score_thresh=0.0)
    torch.manual_seed(0)
    lin = build_model("raw", **kw).eval()
    torch.manual_seed(0)
    sq = build_model("raw", input_transform="sqrt", **kw).eval()
    x = torch.rand(4, 64, 64) ** 2
    out_lin = lin.detect([x.sqrt()])[0]
    out_sq = sq.detect([x])[0]
    assert len(out_sq["scores"]) > 0
    assert torch.equal(out_lin["boxes"], out_sq["boxes"])
    assert torch.equal(out_lin["scores"], out_sq["scores"])
    plain = lin.detect([x])[0]
    assert len(plain["scores"]) != len(out_sq["scores"]) or \
        not torch.equal(plain["scores"], out_sq["scores"])
    with pytest.raises(ValueError, match="input_transform"):
        ModelConfig(kind="rgb", input_transform="sqrt")
