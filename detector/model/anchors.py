"""Anchors fitted to the data: sizes from the training boxes, coverage measured on the real grid.

Fixed anchor sizes ignore the input: a ``packed`` frame is half the size of its mosaic, so
anchors tuned for the mosaic are twice too large for its objects, and a 300 x 200 frame
shows objects at half the scale of a 600 x 400 one. Here the anchors follow the boxes the
model will actually see (in its input's pixels, after packing):

- :func:`anchor_coverage` places the anchors exactly as torchvision's ``AnchorGenerator``
  does on the backbone's feature maps for a frame of the given size, and returns the share of
  ground-truth boxes whose best anchor has IoU >= 0.5 (the RPN's chance to see them as
  positives at all; torchvision's low-quality matches rescue the rest only weakly);
- :func:`fit_anchor_sizes` tries octave ladders ``s0 * 2**level`` (one size per FPN level,
  as torchvision's FPN models use) for ``s0`` on a quarter-octave grid and keeps the one
  with the highest coverage (the smallest on ties).

Boxes: ``[x1, y1, x2, y2]`` float pixels of the model's input.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import torch
from torch import Tensor

#: Candidate smallest anchor sizes: 4 px to 32 px in quarter octaves.
S0_CANDIDATES = tuple(round(4 * 2 ** (k / 4), 2) for k in range(13))


@dataclass(frozen=True)
class BoxSample:
    """The boxes of one training image and the size the model sees it at."""

    height: int
    width: int
    boxes: np.ndarray  # N x 4, xyxy, input pixels


def feature_shapes(backbone_fn: Callable[[Tensor], dict], in_channels: int, height: int,
                   width: int, size_divisible: int = 32) -> list[tuple[int, int]]:
    """The (h, w) of every FPN level for a frame of ``height x width`` (padded as the model
    pads it), found by running ``backbone_fn`` once on zeros."""
    ph = int(np.ceil(height / size_divisible) * size_divisible)
    pw = int(np.ceil(width / size_divisible) * size_divisible)
    with torch.no_grad():
        feats = backbone_fn(torch.zeros(1, in_channels, ph, pw))
    return [tuple(int(v) for v in f.shape[-2:]) for f in feats.values()]


def grid_anchors(sizes: Sequence[Sequence[float]], aspect_ratios: Sequence[float],
                 image_hw: tuple[int, int], padded_hw: tuple[int, int],
                 feature_hw: Sequence[tuple[int, int]]) -> Tensor:
    """All anchors (``A x 4`` xyxy) torchvision's ``AnchorGenerator`` makes for one frame."""
    from torchvision.models.detection.anchor_utils import AnchorGenerator
    from torchvision.models.detection.image_list import ImageList

    gen = AnchorGenerator(tuple(tuple(float(s) for s in lvl) for lvl in sizes),
                          (tuple(float(a) for a in aspect_ratios),) * len(sizes))
    images = ImageList(torch.zeros(1, 1, *padded_hw), [tuple(image_hw)])
    feats = [torch.zeros(1, 1, h, w) for h, w in feature_hw]
    return gen(images, feats)[0]


def anchor_coverage(samples: Sequence[BoxSample], sizes: Sequence[Sequence[float]],
                    aspect_ratios: Sequence[float],
                    feature_hw_of: Callable[[int, int], list[tuple[int, int]]],
                    size_divisible: int = 32, iou: float = 0.5) -> dict:
    """Share of boxes whose best anchor reaches ``iou``, and the median best IoU."""
    from torchvision.ops import box_iou

    best: list[Tensor] = []
    cache: dict[tuple[int, int], Tensor] = {}
    for s in samples:
        if len(s.boxes) == 0:
            continue
        key = (s.height, s.width)
        if key not in cache:
            padded = tuple(int(np.ceil(v / size_divisible) * size_divisible) for v in key)
            cache[key] = grid_anchors(sizes, aspect_ratios, key, padded, feature_hw_of(*key))
        boxes = torch.as_tensor(s.boxes, dtype=torch.float32).reshape(-1, 4)
        best.append(box_iou(boxes, cache[key]).max(dim=1).values)
    if not best:
        return {"boxes": 0, "coverage": None, "median_best_iou": None, "iou": iou}
    v = torch.cat(best)
    return {"boxes": int(v.numel()), "coverage": round(float((v >= iou).float().mean()), 4),
            "median_best_iou": round(float(v.median()), 4), "iou": iou}


def fit_anchor_sizes(samples: Sequence[BoxSample], levels: int, aspect_ratios: Sequence[float],
                     feature_hw_of: Callable[[int, int], list[tuple[int, int]]],
                     size_divisible: int = 32, candidates: Sequence[float] = S0_CANDIDATES,
                     ladder: int = 5) -> tuple[list[list[float]], dict]:
    """The octave ladder with the best coverage and its coverage record (all tries included).

    ``levels``: FPN levels. With as many levels as ``ladder`` sizes (ResNets: 5) each level
    gets one size; otherwise (MobileNetV3: 3 levels) every level carries the whole ladder, as
    torchvision's MobileNet detectors do. Sizes are rounded to 0.01 px.
    """
    tries = []
    for s0 in candidates:
        ladder_sizes = [round(s0 * 2 ** k, 2) for k in range(ladder)]
        sizes = ([[v] for v in ladder_sizes] if levels == ladder
                 else [list(ladder_sizes) for _ in range(levels)])
        cov = anchor_coverage(samples, sizes, aspect_ratios, feature_hw_of, size_divisible)
        tries.append((cov["coverage"] or 0.0, -s0, sizes, cov))
    score, _, sizes, cov = max(tries, key=lambda t: (t[0], t[1]))
    record = dict(cov, sizes=sizes, tried={str(t[2][0][0]): t[0] for t in tries})
    return sizes, record


__all__ = ["BoxSample", "feature_shapes", "grid_anchors", "anchor_coverage", "fit_anchor_sizes",
           "S0_CANDIDATES"]
