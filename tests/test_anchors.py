"""Anchors fitted to the training boxes; coverage measured on torchvision's real anchor grid."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from detector.model.anchors import BoxSample, anchor_coverage, fit_anchor_sizes, grid_anchors

STRIDES = (4, 8, 16, 32, 64)


def _feature_hw(h: int, w: int):
    ph, pw = -(-h // 32) * 32, -(-w // 32) * 32
    return [(-(-ph // s), -(-pw // s)) for s in STRIDES]


def _boxes(size: float, n: int = 12, frame=(100, 150), seed=0):
    rng = np.random.default_rng(seed)
    cx = rng.uniform(size, frame[1] - size, n)
    cy = rng.uniform(size, frame[0] - size, n)
    return np.stack([cx - size / 2, cy - size / 2, cx + size / 2, cy + size / 2], 1)


def test_grid_anchors_match_torchvision_on_a_real_model():
    from detector.model import build_model
    from detector.model.anchors import feature_shapes

    torch.manual_seed(0)
    m = build_model("raw", backbone="resnet18", representation="packed", fpn_channels=32,
                    box_head_width=32, anchor_sizes=[[8], [16], [32], [64], [128]])
    image_list, _ = m.frcnn.transform([torch.zeros(4, 100, 150)])
    feats = list(m.frcnn.backbone.inner(image_list.tensors).values())
    theirs = m.frcnn.rpn.anchor_generator(image_list, feats)[0]
    shapes = feature_shapes(m.frcnn.backbone.inner, 4, 100, 150)
    assert shapes == [tuple(f.shape[-2:]) for f in feats] == _feature_hw(100, 150)
    ours = grid_anchors([[8], [16], [32], [64], [128]], (0.5, 1.0, 2.0), (100, 150), (128, 160),
                        shapes)
    assert torch.equal(ours, theirs)


def test_coverage_is_high_for_matching_sizes_and_low_for_anchors_far_too_large():
    samples = [BoxSample(100, 150, _boxes(8.0, seed=s)) for s in range(4)]
    small = anchor_coverage(samples, [[8], [16], [32], [64], [128]], (0.5, 1.0, 2.0), _feature_hw)
    large = anchor_coverage(samples, [[32], [64], [128], [256], [512]], (0.5, 1.0, 2.0),
                            _feature_hw)
    assert small["boxes"] == 48
    assert small["coverage"] > 0.9
    assert large["coverage"] == 0.0  # an 8 px box in a 32 px anchor: IoU 1/16
    assert anchor_coverage([BoxSample(100, 150, np.zeros((0, 4)))], [[8]] * 5, (1.0,),
                           _feature_hw)["coverage"] is None


@pytest.mark.parametrize("size", [10.0, 20.0])
def test_fit_picks_the_ladder_that_covers_the_boxes(size):
    samples = [BoxSample(100, 150, _boxes(size, seed=s)) for s in range(4)]
    sizes, record = fit_anchor_sizes(samples, 5, (0.5, 1.0, 2.0), _feature_hw)
    assert len(sizes) == 5 and all(len(v) == 1 for v in sizes)
    assert sizes[1][0] == pytest.approx(2 * sizes[0][0])
    assert record["coverage"] == max(record["tried"].values())
    assert record["coverage"] > 0.9
    # the fitted ladder has a size within half an octave of the boxes
    assert min(abs(np.log2(v[0] / size)) for v in sizes) <= 0.5
    shared, _ = fit_anchor_sizes(samples, 3, (1.0,), lambda h, w: _feature_hw(h, w)[:3])
    assert len(shared) == 3 and all(len(v) == 5 for v in shared)
