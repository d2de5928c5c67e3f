"""Copy-paste of masked objects between training images, in linear raw (issue 21, lever 2).

Ghiasi et al. 2021 ("Simple Copy-Paste"): objects cut from another training image along
their instance masks (``masks/ID.png``, :mod:`rawsight_format.masks`) are pasted onto this
one. Here:

- **Level.** In linear raw, a photosite's value is proportional to its radiance times the
  capture's exposure ``H = ISO x exposure_time_s / f_number^2``. Pasted photosites are
  scaled by ``H_target / H_source``, so the object has the raw level its own radiance would
  give under the target capture's settings, then clipped at white. ``rgb`` renditions are
  display-referred (tone-mapped, auto-exposed): their pixels are pasted as they are.
- **Phase.** The other image is optionally mirrored by whole 2 x 2 cells
  (:func:`detector.data.bayer.flip_horizontal`, the mask with it) and moved by an even
  offset (at most ``max_shift_fraction`` of each side), so an R site lands on an R site.
  ``packed`` images are unpacked to the mosaic for the paste and packed again.
- **Boxes.** A pasted object's box is the bounding box of its pasted mask pixels (objects
  with less than ``min_visible`` of their pixels left inside the frame are not pasted).
  Objects of this image that the paste covers get the bounding box of their remaining mask
  pixels; with less than ``min_visible`` of their pixels left they become ignore regions
  (``iscrowd = 1``), with none left they are dropped. Boxes without a mask id stay as they
  are.

What stays unphysical: the pasted object keeps its own capture's noise (scaled by the
exposure ratio: at another ISO or exposure it is not the noise the target capture would
have); it casts no shadow and receives none; its lighting (direction, illuminant colour,
sun or lamp) is its own scene's, as are its scale and perspective against the target's
ground, its depth-of-field and motion blur; its edge is the hard cut of the mask (one ray
per pixel centre), with no mixed edge pixels.

Draws (from the item's generator, in order): the coin; the other item; one uniform per
object of the other item (paste it when below ``object_probability``; at least one is
pasted, then one more integer); the flip; the vertical and horizontal offsets. Items without
a mask neither give nor take objects.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import torch

from ..errors import InputError
from .bayer import flip_horizontal, pack_rggb, unpack_rggb
from .sample import ItemSample


def exposure(camera: Sequence[float]) -> float:
    """``H = ISO x exposure_time_s / f_number^2`` of a camera vector ``[iso, t_s, N, f_mm]``.

    >>> exposure([400, 0.01, 4.0, 35])
    0.25
    """
    return float(camera[0]) * float(camera[1]) / float(camera[2]) ** 2


def to_sites(image: torch.Tensor, representation: str) -> torch.Tensor:
    """``C x H x W`` at mosaic resolution (a packed image is unpacked to ``1 x 2h x 2w``)."""
    return unpack_rggb(image).unsqueeze(0) if representation == "packed" else image


def from_sites(sites: torch.Tensor, representation: str) -> torch.Tensor:
    return pack_rggb(sites[0]).contiguous() if representation == "packed" else sites


def _shifted(arr, top: int, left: int, height: int, width: int):
    """``arr`` (``... x h x w``, numpy or torch) moved by (top, left) onto a zero canvas."""
    h, w = arr.shape[-2:]
    if isinstance(arr, np.ndarray):
        out = np.zeros(arr.shape[:-2] + (height, width), dtype=arr.dtype)
    else:
        out = arr.new_zeros(tuple(arr.shape[:-2]) + (height, width))
    y0, x0, y1, x1 = max(0, top), max(0, left), min(height, top + h), min(width, left + w)
    if y1 > y0 and x1 > x0:
        out[..., y0:y1, x0:x1] = arr[..., y0 - top:y1 - top, x0 - left:x1 - left]
    return out


def mask_box(mask: np.ndarray, object_id: int) -> list[float] | None:
    """``[x1, y1, x2, y2]`` bounding box (pixel edges) of ``mask == object_id``, or None."""
    ys, xs = np.nonzero(mask == object_id)
    if len(xs) == 0:
        return None
    return [float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)]


def paste(sample: ItemSample, source: ItemSample, object_ids: Sequence[int],
          offset: tuple[int, int], flip: bool, min_visible: float = 0.3) -> ItemSample:
    """``sample`` with the objects ``object_ids`` of ``source`` pasted (module doc).

    ``offset = (top, left)`` in mosaic photosites (even for raw representations). Both
    samples need ``mask`` and ``object_ids``. The result carries the combined mask (pasted
    objects get new ids above this image's) and every box's id.
    """
    rep = sample.representation
    if sample.mask is None or source.mask is None:
        raise InputError("copy-paste needs the instance masks of both images")
    top, left = int(offset[0]), int(offset[1])
    if rep != "rgb" and (top % 2 or left % 2):
        raise ValueError(f"a raw paste needs an even offset, got ({top}, {left})")
    Hm, Wm = sample.mask.shape
    src_sites, src_mask = to_sites(source.image, rep), source.mask
    if flip:
        src_sites = src_sites.flip(-1) if rep == "rgb" else flip_horizontal(src_sites)
        src_mask = src_mask[:, ::-1] if rep == "rgb" else flip_horizontal(src_mask)
    moved_sites = _shifted(src_sites, top, left, Hm, Wm)
    moved_mask = _shifted(np.ascontiguousarray(src_mask), top, left, Hm, Wm)
    top_id = int(source.mask.max(initial=0)) + 1
    total = np.bincount(source.mask.ravel(), minlength=top_id)
    inside = np.bincount(moved_mask.ravel(), minlength=top_id)
    kept = [int(o) for o in object_ids
            if 0 < o < top_id and inside[o] > 0 and inside[o] >= min_visible * total[o]]
    if not kept:
        return sample
    region = np.isin(moved_mask, kept)
    ratio = 1.0 if rep == "rgb" else exposure(sample.camera) / exposure(source.camera)
    values = (moved_sites * ratio).clamp(max=1.0) if rep != "rgb" else moved_sites
    sites = to_sites(sample.image, rep).clone()
    where = torch.from_numpy(region).expand_as(sites)
    sites = torch.where(where, values.to(sites.dtype), sites)

    target, ids, mask = _occlude(sample, region, min_visible)
    id_offset = int(max(mask.max(initial=0), ids.max(initial=0)))
    if id_offset + max(kept) > 65535:
        raise InputError("copy-paste: instance ids above 65535")
    mask = mask.copy()
    mask[region] = moved_mask[region] + id_offset
    scale = 0.5 if rep == "packed" else 1.0
    src_ids = np.asarray(source.object_ids)
    boxes, labels, crowd, new_ids = [], [], [], []
    for o in kept:
        k = int(np.nonzero(src_ids == o)[0][0])
        boxes.append(mask_box(mask, o + id_offset))
        labels.append(int(source.target["labels"][k]))
        crowd.append(int(source.target["iscrowd"][k]))
        new_ids.append(o + id_offset)
    target["boxes"] = torch.cat([target["boxes"],
                                 torch.tensor(boxes, dtype=torch.float32) * scale])
    target["labels"] = torch.cat([target["labels"], torch.tensor(labels, dtype=torch.int64)])
    target["iscrowd"] = torch.cat([target["iscrowd"], torch.tensor(crowd, dtype=torch.int64)])
    return sample.replace(image=from_sites(sites, rep), target=target, mask=mask,
                          object_ids=np.concatenate([ids, np.asarray(new_ids, np.int64)]))


def _occlude(sample: ItemSample, region: np.ndarray, min_visible: float
             ) -> tuple[dict, np.ndarray, np.ndarray]:
    """This image's target and box ids after ``region`` is covered (module doc), and its
    mask with the covered pixels set to 0."""
    mask = sample.mask
    top_id = max(int(mask.max(initial=0)), int(np.max(sample.object_ids, initial=0))) + 1
    before = np.bincount(mask.ravel(), minlength=top_id)
    after = np.bincount(mask[~region].ravel(), minlength=top_id)
    uncovered = np.where(region, 0, mask).astype(mask.dtype)
    scale = 0.5 if sample.representation == "packed" else 1.0
    target = dict(sample.target)
    boxes = target["boxes"].clone()
    crowd = target["iscrowd"].clone()
    keep = torch.ones(len(boxes), dtype=torch.bool)
    ids = np.asarray(sample.object_ids, dtype=np.int64)
    for k, o in enumerate(ids.tolist()):
        if o <= 0 or before[o] == 0 or after[o] == before[o]:
            continue
        if after[o] == 0:
            keep[k] = False
            continue
        boxes[k] = torch.tensor(mask_box(uncovered, o), dtype=boxes.dtype) * scale
        if after[o] < min_visible * before[o]:
            crowd[k] = 1
    n = len(keep)
    for key in ("labels", "area"):
        if key in target and len(target[key]) == n:
            target[key] = target[key][keep]
    target["boxes"], target["iscrowd"] = boxes[keep], crowd[keep]
    return target, ids[keep.numpy()], uncovered


class RandomCopyPaste:
    """With probability ``probability``, paste objects of another item (module doc)."""

    takes_sample = True
    needs_masks = True

    def __init__(self, probability: float = 0.5, object_probability: float = 0.5,
                 max_shift_fraction: float = 0.25, min_visible: float = 0.3) -> None:
        for name, v in (("probability", probability), ("object probability",
                                                       object_probability),
                        ("max shift fraction", max_shift_fraction),
                        ("min visible fraction", min_visible)):
            if not 0.0 <= v <= 1.0:
                raise InputError(f"copy-paste {name} must be in [0, 1], got {v}")
        self.probability, self.object_probability = float(probability), float(object_probability)
        self.max_shift_fraction, self.min_visible = float(max_shift_fraction), float(min_visible)

    def __call__(self, sample: ItemSample, *, rng: np.random.Generator, items) -> ItemSample:
        n = len(items)
        if rng.random() >= self.probability or n < 2 or sample.mask is None:
            return sample
        j = int(rng.integers(0, n - 1))
        j += int(j >= sample.index)
        if not items.has_mask(j):
            return sample
        source = items.load_sample(j, with_mask=True)
        m = len(source.object_ids)
        if m == 0:
            return sample
        pick = rng.random(m) < self.object_probability
        if not pick.any():
            pick[int(rng.integers(0, m))] = True
        flip = bool(rng.random() < 0.5)
        Hm, Wm = sample.mask.shape
        cy = int(math.floor(self.max_shift_fraction * Hm / 2))
        cx = int(math.floor(self.max_shift_fraction * Wm / 2))
        offset = (2 * int(rng.integers(-cy, cy + 1)), 2 * int(rng.integers(-cx, cx + 1)))
        return paste(sample, source, source.object_ids[pick].tolist(), offset, flip,
                     self.min_visible)

    def __repr__(self) -> str:
        return (f"RandomCopyPaste(p={self.probability}, objects p={self.object_probability}, "
                f"shift<={self.max_shift_fraction}, min_visible={self.min_visible})")


__all__ = ["RandomCopyPaste", "paste", "exposure", "mask_box", "to_sites", "from_sites"]
