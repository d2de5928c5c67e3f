"""Instance masks: ``masks/ID.png`` (16-bit instance ids) and their COCO run-length encoding.

A mask is an ``H x W`` uint16 image the size of the item's mosaic. Pixel value ``k > 0``
means the pixel centre sees the labelled object whose ``meta/ID.json`` record has
``"id": k``; 0 means no labelled object (street, sky, buildings, props). Ids are the
renderer's object ids, so they are unique within an item, not across items. Masks are the
sharp silhouette at the middle of the exposure, the same silhouette the boxes come from.

>>> ids = np.array([[0, 3, 3], [7, 3, 0]], np.uint16)
>>> instance_mask(ids, [3]).tolist()          # 7 is not a labelled object: it becomes 0
[[0, 3, 3], [0, 3, 0]]
>>> rle = object_rle(instance_mask(ids, [3]), 3)
>>> rle["size"], decode_rle(rle).sum()
([2, 3], 3)
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .errors import InputError


def instance_mask(instances: np.ndarray, object_ids: Iterable[int]) -> np.ndarray:
    """The mask of ``instances`` (``H x W`` ids) with every id not in ``object_ids`` set to 0."""
    ids = np.asarray(instances)
    if ids.ndim != 2:
        raise InputError(f"an instance image must be H x W, got shape {ids.shape}")
    keep = np.asarray(sorted({int(i) for i in object_ids if int(i) > 0}), dtype=np.int64)
    return np.where(np.isin(ids, keep), ids, 0).astype(np.uint16)


def mask_png_bytes(mask: np.ndarray) -> bytes:
    """``H x W`` uint16 mask -> 16-bit greyscale PNG bytes (Pillow, level 6, no time chunk)."""
    from PIL import Image

    mask = np.asarray(mask)
    if mask.ndim != 2 or mask.dtype != np.uint16:
        raise InputError(f"a mask must be H x W uint16, got {mask.shape} {mask.dtype}")
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(mask)).save(buf, format="PNG", optimize=False,
                                                     compress_level=6)
    return buf.getvalue()


def read_mask(path: str | os.PathLike, width: int, height: int) -> np.ndarray:
    """``masks/ID.png`` as an ``H x W`` uint16 array, checked against the item's size."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    try:
        with Image.open(path) as img:
            if img.mode not in ("I;16", "I", "L"):
                raise InputError(f"{path}: a mask must be a 16-bit greyscale PNG, not mode "
                                 f"{img.mode}")
            if img.size != (int(width), int(height)):
                raise InputError(f"{path}: the mask is {img.size[0]} x {img.size[1]}, the item "
                                 f"{width} x {height}")
            arr = np.asarray(img)
    except FileNotFoundError:
        raise InputError(f"{path}: no such mask file") from None
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise InputError(f"{path}: not a readable PNG mask ({exc})") from None
    if arr.min(initial=0) < 0 or arr.max(initial=0) > 65535:
        raise InputError(f"{path}: mask values outside 0..65535")
    return arr.astype(np.uint16)


def object_rle(mask: np.ndarray, object_id: int) -> dict[str, Any]:
    """COCO compressed RLE (``{"size": [h, w], "counts": str}``) of ``mask == object_id``."""
    from pycocotools import mask as coco_mask

    binary = np.asfortranarray((np.asarray(mask) == int(object_id)).astype(np.uint8))
    rle = coco_mask.encode(binary)
    return {"size": [int(v) for v in rle["size"]], "counts": rle["counts"].decode("ascii")}


def decode_rle(rle: dict[str, Any]) -> np.ndarray:
    """The ``H x W`` uint8 0/1 image of a COCO compressed RLE (the inverse of :func:`object_rle`)."""
    from pycocotools import mask as coco_mask

    counts = rle["counts"]
    return coco_mask.decode({"size": list(rle["size"]),
                             "counts": counts.encode("ascii") if isinstance(counts, str) else counts})
