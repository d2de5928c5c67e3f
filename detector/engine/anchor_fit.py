"""Anchor sizes for a training run, fitted to its training boxes as the model sees them.

See :mod:`detector.model.anchors` for the fit itself; this module reads the boxes of a
training set (annotations only, no images decoded) and builds the probe backbone whose
feature-map sizes place the anchors.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .config import TrainConfig


def training_box_samples(dataset, representation: str, include_difficult: bool = False,
                         resize: tuple[int, int] | None = None) -> list:
    """:class:`~detector.model.anchors.BoxSample` of every training item (boxes as the model
    sees them: halved for ``packed``; scaled as torchvision's transform scales them for an
    rgb model with ``resize = (min_size, max_size)``), read from the annotations where the
    dataset has them (no image is decoded), else from its items."""
    from ..model.anchors import BoxSample

    scale = 0.5 if representation == "packed" else 1.0
    out = []
    for i in range(len(dataset)):
        ds, j = dataset.locate(i) if hasattr(dataset, "locate") else (dataset, i)
        if hasattr(ds, "annotation") and hasattr(ds, "image_size"):
            h, w = ds.image_size(j)
            boxes = [o.box for o in ds.annotation(j).objects
                     if include_difficult or not o.difficult]
            boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4) * scale
        else:
            image, target, _ = ds[j]
            h, w = image.shape[-2:]
            keep = (target["iscrowd"] == 0) | include_difficult
            boxes = target["boxes"][keep].double().numpy().reshape(-1, 4)
        if resize is not None:
            r = min(resize[0] / min(h, w), resize[1] / max(h, w))
            h, w, boxes = math.floor(h * r), math.floor(w * r), boxes * r
        out.append(BoxSample(height=int(h), width=int(w), boxes=boxes))
    return out


def fit_anchors(cfg: "TrainConfig", train_ds, model_kwargs: dict) -> dict:
    """Anchor sizes for ``cfg`` fitted to the training boxes (see the module doc)."""
    import torch

    from ..model import ModelConfig, build_from_config
    from ..model.anchors import anchor_coverage, feature_shapes, fit_anchor_sizes
    from ..model.backbone import FPN_LEVELS, default_anchor_sizes

    mc = ModelConfig(kind=cfg.model, **model_kwargs)
    with torch.random.fork_rng():
        probe = build_from_config(mc).frcnn.backbone.inner.eval()
    shapes: dict[tuple[int, int], list] = {}

    def feature_hw_of(h: int, w: int):
        if (h, w) not in shapes:
            shapes[(h, w)] = feature_shapes(probe, mc.in_channels, h, w, mc.size_divisible)
        return shapes[(h, w)]

    resize = (mc.min_size, mc.max_size) if mc.min_size is not None else None
    samples = training_box_samples(train_ds, mc.representation, cfg.train_difficult, resize)
    sizes, record = fit_anchor_sizes(samples, FPN_LEVELS[mc.backbone], mc.aspect_ratios,
                                     feature_hw_of, mc.size_divisible)
    default = [list(v) for v in default_anchor_sizes(mc.backbone)]
    record["default_sizes"] = default
    record["default_coverage"] = anchor_coverage(samples, default, mc.aspect_ratios,
                                                 feature_hw_of, mc.size_divisible)["coverage"]
    record["aspect_ratios"] = list(mc.aspect_ratios)
    return record


__all__ = ["training_box_samples", "fit_anchors"]
