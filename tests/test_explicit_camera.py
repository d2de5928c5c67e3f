"""The camera vector is an explicit forward argument, and the outputs are bit-identical to the
stateful path it replaced (the settings set on the backbone, then torchvision's own
``GeneralizedRCNN.forward``), kept here as the reference."""

from __future__ import annotations

from collections import OrderedDict

import pytest
import torch
from torch import nn
from torchvision.models.detection import FasterRCNN

from detector.data.camera import CameraStats
from detector.model import build_model
from detector.model.backbone import ConditionedBackbone, channel_gate

SMALL = dict(box_batch_size_per_image=32, box_head_width=128, rpn_batch_size_per_image=64,
             rpn_pre_nms_top_n_train=256, rpn_post_nms_top_n_train=128,
             rpn_pre_nms_top_n_test=200, rpn_post_nms_top_n_test=100)
CAMERAS = torch.tensor([[100.0, 1 / 1000, 2.8, 18.0], [3200.0, 1 / 15, 11.0, 55.0]])


def build(kind, **kw):
    torch.manual_seed(0)
    stats = CameraStats.fit(CAMERAS.double().numpy()) if kind == "raw-cam" else None
    return build_model(kind, backbone="resnet18", camera_stats=stats, **SMALL, **kw)


def batch(channels: int):
    g = torch.Generator().manual_seed(0)
    images = [torch.rand(channels, h, w, generator=g) for h, w in ((64, 96), (80, 64))]
    targets = [{"boxes": torch.tensor([[8.0, 10.0, 40.0, 30.0], [50.0, 20.0, 60.0, 50.0]]),
                "labels": torch.tensor([1, 2])},
               {"boxes": torch.zeros((0, 4)), "labels": torch.zeros((0,), dtype=torch.int64)}]
    return images, targets


class StatefulReferenceBackbone(nn.Module):
    """The backbone as it was before the camera became an argument: the settings are module
    state set before the forward (the old ``conditioned`` block); same submodules."""

    def __init__(self, new: ConditionedBackbone, cameras) -> None:
        super().__init__()
        self.inner, self.encoder = new.inner, new.encoder
        self.out_channels, self.repeat_input = new.out_channels, new.repeat_input
        self.cameras = cameras

    def forward(self, x):
        if self.repeat_input > 1:
            x = x.expand(-1, self.repeat_input, -1, -1) if x.shape[1] == 1 else x
        feats = self.inner(x)
        if self.encoder is None:
            return feats
        scale, shift = self.encoder(self.cameras.to(device=x.device))
        scale = scale.to(x.dtype)
        shift = None if shift is None else shift.to(x.dtype)
        out = OrderedDict()
        for k, f in feats.items():
            out[k] = channel_gate(f, scale, shift)
        return out


def reference_forward(model, images, targets=None, cameras=None):
    """The old path: torchvision's unmodified ``FasterRCNN.forward`` on a stateful backbone."""
    new = model.frcnn.backbone
    model.frcnn.backbone = StatefulReferenceBackbone(new, cameras if model.uses_camera else None)
    try:
        return FasterRCNN.forward(model.frcnn, list(images), targets)
    finally:
        model.frcnn.backbone = new


@pytest.mark.parametrize("kind,kw", [
    ("rgb", {}),
    ("raw", {}),
    ("raw-cam", {}),
    ("raw-cam", {"representation": "packed", "gate": "film", "attention": False}),
])
def test_explicit_camera_path_is_bit_identical_to_the_stateful_one(kind, kw):
    model = build(kind, **kw)
    if model.uses_camera:  # a trained-looking gate, so the camera really changes the features
        torch.manual_seed(1)
        for p in model.frcnn.backbone.encoder.parameters():
            p.data.add_(0.3 * torch.randn_like(p))
    channels = model.in_channels
    images, targets = batch(channels)
    model.eval()
    model.frcnn.roi_heads.score_thresh = 0.0  # many detections: a strong comparison
    with torch.no_grad():
        new = model(images, CAMERAS)
        old = reference_forward(model, images, cameras=CAMERAS)
    assert sum(len(d["boxes"]) for d in new) > 0
    for a, b in zip(new, old):
        for k in ("boxes", "labels", "scores"):
            assert torch.equal(a[k], b[k]), k
    model.train()
    grads = []
    for forward in (lambda: model(images, CAMERAS, targets),
                    lambda: reference_forward(model, images, targets, CAMERAS)):
        torch.manual_seed(7)  # the samplers draw from torch's global RNG
        model.zero_grad(set_to_none=True)
        losses = forward()
        sum(losses.values()).backward()
        grads.append(({k: v.detach() for k, v in losses.items()},
                      {n: p.grad.clone() for n, p in model.named_parameters()
                       if p.grad is not None}))
    (loss_new, grad_new), (loss_old, grad_old) = grads
    assert list(loss_new) == list(loss_old)
    assert all(torch.equal(loss_new[k], loss_old[k]) for k in loss_new)
    assert set(grad_new) == set(grad_old) and grad_new
    assert all(torch.equal(grad_new[n], grad_old[n]) for n in grad_new)


def test_backbone_keeps_no_camera_state_and_is_reentrant():
    model = build("raw-cam")
    with torch.no_grad():
        for p in model.frcnn.backbone.encoder.parameters():
            p.add_(0.3 * torch.randn_like(p))
    backbone = model.eval().frcnn.backbone
    x = torch.rand(2, 1, 64, 96)
    with torch.no_grad():
        a = backbone(x, CAMERAS)
        b = backbone(x, CAMERAS.flip(0))  # interleaved calls do not see each other's settings
        a2 = backbone(x, CAMERAS)
    assert all(torch.equal(a[k], a2[k]) for k in a)
    assert not all(torch.equal(a[k], b[k]) for k in a)
    state = {k for k, v in vars(backbone).items() if isinstance(v, torch.Tensor)}
    assert not state, f"tensor attributes on the backbone: {state}"
    with pytest.raises(RuntimeError, match="camera-conditioned"):
        backbone(x)
