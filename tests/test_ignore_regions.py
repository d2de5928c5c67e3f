"""Difficult boxes as ignore regions in the RPN's and the box head's samplers."""

from __future__ import annotations

import torch

from detector.model import build_model
from detector.model.ignore_regions import IgnoreAwareRPN, IgnoreAwareRoIHeads, split_targets


def _model():
    torch.manual_seed(0)
    return build_model("raw", backbone="resnet18", representation="packed",
                       box_batch_size_per_image=16, box_head_width=32, fpn_channels=32,
                       anchor_sizes=[[8], [16], [32], [64], [128]])


def _targets(crowd):
    boxes = torch.tensor([[4.0, 4.0, 28.0, 40.0], [40.0, 10.0, 60.0, 30.0]])
    return [{"boxes": boxes, "labels": torch.tensor([1, 2]), "iscrowd": torch.tensor(crowd)}]


def _anchors(model, size=(64, 64)):
    images = [torch.zeros(4, *size)]
    image_list, _ = model.frcnn.transform(images)
    feats = list(model.frcnn.backbone.inner(image_list.tensors).values())
    return model.frcnn.rpn.anchor_generator(image_list, feats)


def test_model_uses_the_ignore_aware_samplers():
    m = _model()
    assert isinstance(m.frcnn.rpn, IgnoreAwareRPN)
    assert isinstance(m.frcnn.roi_heads, IgnoreAwareRoIHeads)


def test_rpn_anchors_on_a_difficult_box_are_neither_positive_nor_negative():
    m = _model()
    anchors = _anchors(m)
    rpn = m.frcnn.rpn
    plain, _ = rpn.assign_targets_to_anchors(anchors, _targets([0, 0]))
    ignored, _ = rpn.assign_targets_to_anchors(anchors, _targets([0, 1]))
    only_real, _ = rpn.assign_targets_to_anchors(anchors, split_targets(_targets([0, 1]))[0])
    p, i, r = plain[0], ignored[0], only_real[0]
    # the anchors that were positives of box 2 are now ignored, not background
    on_difficult = (p == 1) & (r == 0)
    assert on_difficult.any()
    assert bool((i[on_difficult] == -1).all())
    # anchors of the real box keep their labels; no anchor becomes positive on the difficult box
    assert torch.equal(i[r == 1], r[r == 1])
    assert int((i == 1).sum()) == int((r == 1).sum())
    # without any difficult box, the labels are torchvision's
    assert torch.equal(p, rpn.assign_targets_to_anchors(anchors, [
        {"boxes": _targets([0, 0])[0]["boxes"], "labels": torch.tensor([1, 2])}])[0][0])


def test_box_head_skips_proposals_on_difficult_boxes():
    m = _model()
    heads = m.frcnn.roi_heads
    torch.manual_seed(1)
    difficult = torch.tensor([40.0, 10.0, 60.0, 30.0])
    proposals = [torch.cat([difficult + torch.randn(30, 4) * 0.5,
                            torch.tensor([[4.0, 4.0, 28.0, 40.0]]),
                            torch.tensor([[0.0, 50.0, 10.0, 60.0]] * 5)])]
    props, _, labels, _ = heads.select_training_samples(proposals, _targets([0, 1]))
    from torchvision.ops import box_iou
    iou_difficult = box_iou(difficult[None], props[0])[0]
    # no sampled proposal sits on the difficult box, and none is labelled with its class
    assert bool((iou_difficult[labels[0] == 0] < 0.5).all())
    assert not bool((labels[0] == 2).any())
    assert bool((labels[0] == 1).any())


def test_losses_are_finite_with_only_difficult_boxes():
    m = _model()
    m.train()
    targets = _targets([1, 1])
    losses = m.compute_losses([torch.rand(4, 64, 64)], None, targets)
    assert all(torch.isfinite(v) for v in losses.values())
    assert float(losses["loss_box_reg"].detach()) == 0.0
