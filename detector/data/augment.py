"""Augmentations that keep the Bayer phase, with their box transforms.

A transform is ``t(image, target, *, rng, representation) -> (image, target)``:
``image`` a ``C x H x W`` tensor in one of the representations of
:class:`detector.data.dataset.RawDetectionDataset`, ``target`` its torchvision target
(``boxes`` ``[N, 4]`` ``x1, y1, x2, y2`` in the image's pixel coordinates), ``rng`` a
numpy Generator (the only source of randomness; the dataset seeds it per item).

Phase rules, for the ``mosaic`` representation (site (0, 0) must stay red):

- horizontal flip: whole 2 x 2 cells are mirrored (:func:`detector.data.bayer.
  flip_horizontal`); a plain flip would turn RGGB into GRBG. Boxes: ``x -> W - x``.
  ``packed`` and ``rgb`` images are flipped plainly (flipping each packed plane is the
  same operation as the cell flip of the mosaic).
- crops: at even offsets with even sizes (also for ``rgb``, so that crops of the same
  item line up across representations); ``packed`` crops at any offset (one packed pixel
  is one 2 x 2 cell). Boxes are shifted, clipped to the window, and dropped when less
  than ``min_visible`` of their area is left or when under one pixel wide or high.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from ..errors import InputError
from .bayer import crop_mosaic, flip_horizontal

PER_BOX_KEYS = ("boxes", "labels", "area", "iscrowd")


def hflip_boxes(boxes: torch.Tensor, width: float) -> torch.Tensor:
    """Mirror ``[N, 4]`` ``x1, y1, x2, y2`` boxes in an image ``width`` wide.

    >>> hflip_boxes(torch.tensor([[0., 1., 10., 5.]]), 60).tolist()
    [[50.0, 1.0, 60.0, 5.0]]
    """
    out = boxes.clone()
    out[:, 0] = width - boxes[:, 2]
    out[:, 2] = width - boxes[:, 0]
    return out


def crop_boxes(boxes: torch.Tensor, top: float, left: float, height: float, width: float,
               min_visible: float = 0.25) -> tuple[torch.Tensor, torch.Tensor]:
    """Boxes in the coordinates of a crop window, clipped, and which of them to keep.

    Returns ``(boxes [M, 4], keep [N] bool)``; a box is kept when at least ``min_visible``
    of its area and at least one pixel in each direction lie inside the window.

    >>> b, keep = crop_boxes(torch.tensor([[10., 10., 30., 20.], [0., 0., 4., 4.]]), 8, 20, 20, 20)
    >>> b.tolist(), keep.tolist()
    ([[0.0, 2.0, 10.0, 12.0]], [True, False])
    """
    shifted = boxes - torch.tensor([left, top, left, top], dtype=boxes.dtype)
    clipped = shifted.clone()
    clipped[:, 0::2] = shifted[:, 0::2].clamp(0, width)
    clipped[:, 1::2] = shifted[:, 1::2].clamp(0, height)
    w = clipped[:, 2] - clipped[:, 0]
    h = clipped[:, 3] - clipped[:, 1]
    area0 = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    keep = (w >= 1) & (h >= 1) & (w * h >= min_visible * area0)
    return clipped[keep], keep


def _filter(target: dict, keep: torch.Tensor) -> dict:
    out = dict(target)
    for k in PER_BOX_KEYS:
        if k in out and k != "boxes":
            out[k] = out[k][keep]
    return out


def _check_rep(representation: str) -> None:
    if representation not in ("mosaic", "packed", "rgb"):
        raise InputError(f"unknown representation {representation!r}")


def hflip(image: torch.Tensor, target: dict, representation: str) -> tuple[torch.Tensor, dict]:
    """Phase-preserving horizontal flip of an image and its boxes (see module doc)."""
    _check_rep(representation)
    W = image.shape[-1]
    image = flip_horizontal(image) if representation == "mosaic" else image.flip(-1)
    target = dict(target)
    target["boxes"] = hflip_boxes(target["boxes"], W)
    return image, target


def crop(image: torch.Tensor, target: dict, representation: str, top: int, left: int,
         height: int, width: int, min_visible: float = 0.25) -> tuple[torch.Tensor, dict]:
    """Crop window (even offsets and sizes except for ``packed``) and its boxes."""
    _check_rep(representation)
    if representation == "packed":
        H, W = image.shape[-2:]
        if top < 0 or left < 0 or height <= 0 or width <= 0 or top + height > H \
                or left + width > W:
            raise ValueError(f"crop window top={top} left={left} {height} x {width} does not "
                             f"fit a {H} x {W} image")
        image = image[..., top:top + height, left:left + width]
    else:
        image = crop_mosaic(image, top, left, height, width)
    boxes, keep = crop_boxes(target["boxes"], top, left, height, width, min_visible)
    target = _filter(target, keep)
    target["boxes"] = boxes
    return image.contiguous(), target


class Compose:
    """Apply transforms in order, all drawing from the same generator."""

    def __init__(self, transforms: Sequence) -> None:
        self.transforms = list(transforms)

    def __call__(self, image, target, *, rng: np.random.Generator, representation: str):
        for t in self.transforms:
            image, target = t(image, target, rng=rng, representation=representation)
        return image, target

    def __repr__(self) -> str:
        return f"Compose({self.transforms!r})"


class RandomHorizontalFlip:
    """Phase-preserving horizontal flip with probability ``p``."""

    def __init__(self, p: float = 0.5) -> None:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"flip probability must be in [0, 1], got {p}")
        self.p = float(p)

    def __call__(self, image, target, *, rng: np.random.Generator, representation: str):
        if rng.random() < self.p:
            return hflip(image, target, representation)
        return image, target

    def __repr__(self) -> str:
        return f"RandomHorizontalFlip(p={self.p})"


class RandomBayerCrop:
    """Random crop to ``height x width`` (in the image's own pixels), phase kept.

    For ``mosaic`` and ``rgb`` the window's offsets are even (``height`` and ``width``
    must be even); for ``packed`` any integer offset. An image smaller than the window is
    returned unchanged.
    """

    def __init__(self, height: int, width: int, min_visible: float = 0.25) -> None:
        if height <= 0 or width <= 0:
            raise ValueError(f"crop size must be positive, got {height} x {width}")
        if not 0.0 <= min_visible <= 1.0:
            raise ValueError(f"min_visible must be in [0, 1], got {min_visible}")
        self.height, self.width, self.min_visible = int(height), int(width), float(min_visible)

    def __call__(self, image, target, *, rng: np.random.Generator, representation: str):
        H, W = image.shape[-2:]
        h, w = self.height, self.width
        if h > H or w > W:
            return image, target
        step = 1 if representation == "packed" else 2
        if step == 2 and (h % 2 or w % 2):
            raise ValueError(f"a Bayer crop of a {representation} image needs an even size, "
                             f"got {h} x {w}")
        top = int(rng.integers(0, (H - h) // step + 1)) * step
        left = int(rng.integers(0, (W - w) // step + 1)) * step
        return crop(image, target, representation, top, left, h, w, self.min_visible)

    def __repr__(self) -> str:
        return f"RandomBayerCrop({self.height}, {self.width}, min_visible={self.min_visible})"


def default_train_transforms() -> Compose:
    """The training augmentation used by default: a phase-preserving horizontal flip."""
    return Compose([RandomHorizontalFlip(0.5)])
