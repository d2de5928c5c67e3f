"""Large-scale jitter that keeps the Bayer phase (issue 21, lever 1).

Ghiasi et al. 2021 ("Simple Copy-Paste is a Strong Data Augmentation Method for Instance
Segmentation"): resize the image by a random factor ``s`` (here uniform in ``[scale_min,
scale_max]``, e.g. 0.3-2.0 of the frame's sides), then crop (``s > 1``) or pad (``s < 1``,
with 0, the black level) back to the image's own size. The window's position is random
too, so small scales also translate the image.

Phase rules (site (0, 0) stays red):

- ``mosaic`` (``1 x H x W``): resized per packed plane (:func:`detector.data.bayer.pack_rggb`
  -> 4 planes R, G1, G2, B, each resized, re-interleaved), so an R site stays an R site;
  the resized size and the placement offset are whole 2 x 2 cells (even in photosites).
  Resizing each plane on its own grid shifts the planes against each other by
  ``0.5 (1/s - 1)`` photosites at most (half a site at ``s = 0.5``), the same
  approximation the ``packed`` representation makes by stacking the planes.
- ``packed`` (``4 x H/2 x W/2``): the planes resized as they are; any integer offset (one
  packed pixel is one cell).
- ``rgb`` (``3 x H x W``): resized plainly, sizes and offsets even as for the mosaic, so the
  same draws give the same geometry in every representation.

Resizing is bilinear with antialiasing (a triangle filter over the photosites of one
colour when shrinking): in linear raw that is the mean a coarser sensor would record. The
noise of the result is not a capture's: shrinking averages it down, enlarging correlates
it (what stays unphysical).

Boxes (``[x1, y1, x2, y2]`` pixel edges, x2/y2 exclusive) are scaled by the actual size
ratio, shifted by the offset and clipped to the frame. A box left with less than
``min_visible`` of its (scaled) area inside the frame becomes an ignore region
(``iscrowd = 1``: neither positive nor negative in training,
:mod:`detector.model.ignore_regions`); a box with nothing inside is dropped.
:data:`MIN_VISIBLE_FRACTION` (0.3) is the default.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ..errors import InputError
from .bayer import pack_rggb, unpack_rggb

#: Default share of a box's area that must stay in the frame for it to stay a training box.
MIN_VISIBLE_FRACTION = 0.3
#: Keys of a torchvision target that hold one entry per box.
PER_BOX_KEYS = ("boxes", "labels", "area", "iscrowd")


def cell_size(representation: str) -> int:
    """Pixels of the representation per 2 x 2 Bayer cell side (1 for packed, else 2)."""
    if representation not in ("mosaic", "packed", "rgb"):
        raise InputError(f"unknown representation {representation!r}")
    return 1 if representation == "packed" else 2


def resize_image(image: torch.Tensor, representation: str, height: int,
                 width: int) -> torch.Tensor:
    """``C x H x W`` image resized to ``C x height x width``, phase kept (see module doc).

    >>> m = torch.zeros(1, 4, 6); m[0, 0::2, 0::2] = 1.0   # only the R sites lit
    >>> r = resize_image(m, "mosaic", 8, 12)
    >>> float(r[0, 0::2, 0::2].min()), float(r[0, 1::2, :].max())
    (1.0, 0.0)
    """
    import torch.nn.functional as F

    kw = dict(mode="bilinear", align_corners=False, antialias=True)
    if representation == "mosaic":
        if height % 2 or width % 2:
            raise ValueError(f"a mosaic resize needs an even size, got {height} x {width}")
        planes = pack_rggb(image)  # 1 x 4 x H/2 x W/2
        out = F.interpolate(planes, size=(height // 2, width // 2), **kw)
        return unpack_rggb(out)
    return F.interpolate(image.unsqueeze(0), size=(height, width), **kw)[0]


def place_image(image: torch.Tensor, top: int, left: int, height: int,
                width: int) -> torch.Tensor:
    """``C x height x width`` canvas of zeros with ``image`` put at (``top``, ``left``)
    (negative offsets crop it)."""
    c, h, w = image.shape
    out = image.new_zeros((c, height, width))
    y0, x0 = max(0, top), max(0, left)
    y1, x1 = min(height, top + h), min(width, left + w)
    if y1 > y0 and x1 > x0:
        out[:, y0:y1, x0:x1] = image[:, y0 - top:y1 - top, x0 - left:x1 - left]
    return out


def boxes_in_frame(target: dict, boxes: torch.Tensor, height: float, width: float,
                   min_visible: float) -> dict:
    """``target`` with ``boxes`` (``[N, 4]``, already moved into the frame's coordinates)
    clipped to ``height x width``: boxes with nothing inside are dropped, boxes with less
    than ``min_visible`` of their area inside become ignore regions (``iscrowd = 1``).

    >>> t = {"boxes": torch.zeros(3, 4), "labels": torch.tensor([1, 2, 3]),
    ...      "iscrowd": torch.tensor([0, 0, 0])}
    >>> b = torch.tensor([[2., 2., 6., 6.], [8., 0., 16., 4.], [20., 0., 24., 4.]])
    >>> out = boxes_in_frame(t, b, 10, 10, 0.3)
    >>> out["boxes"].tolist(), out["iscrowd"].tolist()
    ([[2.0, 2.0, 6.0, 6.0], [8.0, 0.0, 10.0, 4.0]], [0, 1])
    """
    area0 = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    clipped = boxes.clone()
    clipped[:, 0::2] = boxes[:, 0::2].clamp(0, width)
    clipped[:, 1::2] = boxes[:, 1::2].clamp(0, height)
    w = clipped[:, 2] - clipped[:, 0]
    h = clipped[:, 3] - clipped[:, 1]
    keep = (w > 0) & (h > 0)
    visible = torch.where(area0 > 0, w * h / area0.clamp_min(1e-12), torch.zeros_like(area0))
    out = dict(target)
    n = len(boxes)
    for k in PER_BOX_KEYS:
        if k in out and k != "boxes" and len(out[k]) == n:
            out[k] = out[k][keep]
    out["boxes"] = clipped[keep]
    if "iscrowd" in out:
        crowd = out["iscrowd"].clone()
        crowd[visible[keep] < min_visible] = 1
        out["iscrowd"] = crowd
    return out


def jitter(image: torch.Tensor, target: dict, representation: str, size: tuple[int, int],
           offset: tuple[int, int], min_visible: float = MIN_VISIBLE_FRACTION
           ) -> tuple[torch.Tensor, dict]:
    """Resize ``image`` (``C x H x W``) to ``size = (h, w)``, place it at ``offset = (top,
    left)`` on an ``H x W`` canvas, and move the boxes with it (module doc).

    For ``mosaic`` and ``rgb`` ``size`` and ``offset`` must be even.
    """
    H, W = image.shape[-2:]
    h, w = int(size[0]), int(size[1])
    top, left = int(offset[0]), int(offset[1])
    if cell_size(representation) == 2 and any(v % 2 for v in (h, w, top, left)):
        raise ValueError(f"a {representation} jitter needs even sizes and offsets, got "
                         f"{h} x {w} at ({top}, {left})")
    resized = image if (h, w) == (H, W) else resize_image(image, representation, h, w)
    out = place_image(resized, top, left, H, W)
    sx, sy = w / W, h / H
    scale = torch.tensor([sx, sy, sx, sy], dtype=target["boxes"].dtype)
    shift = torch.tensor([left, top, left, top], dtype=target["boxes"].dtype)
    boxes = target["boxes"] * scale + shift
    return out.contiguous(), boxes_in_frame(target, boxes, H, W, min_visible)


def _offset(rng: np.random.Generator, size: int, new: int) -> int:
    """A random placement of ``new`` cells in ``size`` cells (crop if larger, pad if smaller)."""
    lo, hi = min(0, size - new), max(0, size - new)
    return int(rng.integers(lo, hi + 1))


class LargeScaleJitter:
    """Random resize by ``s ~ U[scale_min, scale_max]``, then crop or pad back (module doc).

    Draws, in order: ``s``, the vertical offset, the horizontal offset (three draws per
    image, whatever the representation, so one seed gives one geometry everywhere).
    """

    def __init__(self, scale_min: float = 0.3, scale_max: float = 2.0,
                 min_visible: float = MIN_VISIBLE_FRACTION) -> None:
        if not (math.isfinite(scale_min) and math.isfinite(scale_max)
                and 0 < scale_min <= scale_max):
            raise InputError(f"jitter scale range must be 0 < min <= max, got {scale_min} to "
                             f"{scale_max}")
        if not 0.0 <= min_visible <= 1.0:
            raise InputError(f"min visible fraction must be in [0, 1], got {min_visible}")
        self.scale_min, self.scale_max = float(scale_min), float(scale_max)
        self.min_visible = float(min_visible)

    def __call__(self, image, target, *, rng: np.random.Generator, representation: str):
        cell = cell_size(representation)
        H, W = image.shape[-2:]
        hc, wc = H // cell, W // cell
        s = float(rng.uniform(self.scale_min, self.scale_max))
        nh, nw = max(1, int(math.floor(s * hc + 0.5))), max(1, int(math.floor(s * wc + 0.5)))
        top, left = _offset(rng, hc, nh), _offset(rng, wc, nw)
        return jitter(image, target, representation, (nh * cell, nw * cell),
                      (top * cell, left * cell), self.min_visible)

    def __repr__(self) -> str:
        return (f"LargeScaleJitter({self.scale_min}, {self.scale_max}, "
                f"min_visible={self.min_visible})")


__all__ = ["LargeScaleJitter", "jitter", "resize_image", "place_image", "boxes_in_frame",
           "cell_size", "MIN_VISIBLE_FRACTION"]
