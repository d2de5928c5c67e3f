"""What a canonical dataset holds: objects per class, box sizes, camera settings.

Box sizes use COCO's buckets on the box area in the mosaic's pixels: ``small`` below
32^2, ``medium`` below 96^2, ``large`` from 96^2 up. Camera settings are histogrammed in
stops (log2; log2 of the focal length too, for a common axis), with the edges given in
physical units. Reads meta and annotation files only, never the images.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from rawsight_format.camera import CAMERA_KEYS, CAMERA_UNITS
from rawsight_format.schema import CATEGORIES

from ..errors import InputError

SIZE_BUCKETS = (("small", 0.0, 32.0 ** 2), ("medium", 32.0 ** 2, 96.0 ** 2),
                ("large", 96.0 ** 2, math.inf))


def size_bucket(area: float) -> str:
    """COCO size bucket of a box area in pixels.

    >>> size_bucket(31 * 31), size_bucket(32 * 32), size_bucket(96 * 96)
    ('small', 'medium', 'large')
    """
    for name, lo, hi in SIZE_BUCKETS:
        if lo <= area < hi:
            return name
    return "large"


def _histogram(values: list[float], bins: int) -> dict:
    good = np.array([v for v in values if isinstance(v, (int, float)) and math.isfinite(v)
                     and v > 0], dtype=np.float64)
    out: dict[str, Any] = {"count": int(good.size), "missing": len(values) - int(good.size)}
    if good.size == 0:
        out.update(min=None, max=None, median=None, distinct=0, edges=[], counts=[])
        return out
    logs = np.log2(good)
    lo, hi = float(logs.min()), float(logs.max())
    if hi - lo < 1e-9:
        lo, hi = lo - 0.5, hi + 0.5
    counts, edges = np.histogram(logs, bins=bins, range=(lo, hi))
    out.update(min=float(good.min()), max=float(good.max()), median=float(np.median(good)),
               distinct=int(np.unique(good).size), edges=[float(2.0 ** e) for e in edges],
               counts=[int(c) for c in counts])
    return out


def dataset_stats(root: str | os.PathLike, split: str | None = None, bins: int = 12) -> dict:
    """Statistics of a canonical dataset (or one split of it) as a JSON-able dict.

    An item whose meta or annotation file is bad is left out; ``problems`` holds one
    sentence naming each such file.
    """
    from .dataset import RawDetectionDataset

    # An explicit fill keeps items with missing settings in; the histograms use the raw
    # meta values and count the missing ones.
    ds = RawDetectionDataset(root, "mosaic", split=split, fill_policy="median",
                             camera_fill={k: 1.0 for k in CAMERA_KEYS}, skip_bad_items=True)
    problems = list(ds.problems)  # one sentence per bad file; the other items still count
    names = list(CATEGORIES.values())
    objects = {n: 0 for n in names}
    difficult = {n: 0 for n in names}
    images_with = {n: 0 for n in names}
    sizes = {n: {b: 0 for b, _, _ in SIZE_BUCKETS} for n in names}
    per_image: list[int] = []
    image_sizes: dict[str, int] = {}
    camera_values: dict[str, list] = {k: [] for k in CAMERA_KEYS}
    for i in range(len(ds)):
        try:
            ann = ds.annotation(i)
        except InputError as exc:
            problems.append(str(exc))
            continue
        meta = ds.meta(i)
        key = f"{meta['height']}x{meta['width']}"
        image_sizes[key] = image_sizes.get(key, 0) + 1
        for k in CAMERA_KEYS:
            camera_values[k].append(meta["camera"].get(k))
        per_image.append(len(ann.objects))
        seen = set()
        for o in ann.objects:
            x1, y1, x2, y2 = o.box
            objects[o.name] += 1
            difficult[o.name] += int(o.difficult)
            sizes[o.name][size_bucket((x2 - x1) * (y2 - y1))] += 1
            seen.add(o.name)
        for n in seen:
            images_with[n] += 1
    total_sizes = {b: sum(sizes[n][b] for n in names) for b, _, _ in SIZE_BUCKETS}
    return {
        "dataset": str(ds.root), "source": ds.source, "split": split, "images": len(per_image),
        "image_sizes": image_sizes,
        "objects": {"total": sum(objects.values()), "per_class": objects,
                    "difficult": difficult, "images_with_class": images_with,
                    "per_image_mean": float(np.mean(per_image)) if per_image else 0.0,
                    "images_without_objects": int(sum(1 for n in per_image if n == 0))},
        "box_sizes": {"buckets": {b: [lo, hi if math.isfinite(hi) else None]
                                  for b, lo, hi in SIZE_BUCKETS},
                      "total": total_sizes, "per_class": sizes},
        "camera": {k: _histogram(camera_values[k], bins) for k in CAMERA_KEYS},
        "problems": problems,
    }


def _exposure_label(v: float, _pos=None) -> str:
    """Exposure tick label: ``1/250`` below a second.

    >>> _exposure_label(0.004), _exposure_label(2.0)
    ('1/250', '2')
    """
    return f"1/{1 / v:.4g}" if 0 < v < 1 else f"{v:.4g}"


def plot_stats(stats: dict, path: str | os.PathLike) -> Path:
    """A 2 x 3 PNG figure of :func:`dataset_stats`: classes, sizes, four camera histograms."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    from rawsight_format.atomic import atomic_write_bytes

    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    names = list(stats["objects"]["per_class"])
    ax = axes[0, 0]
    counts = [stats["objects"]["per_class"][n] for n in names]
    ax.bar(names, counts, color=["#4C72B0", "#DD8452", "#55A868"][:len(names)])
    for x, c in enumerate(counts):
        ax.text(x, c, str(c), ha="center", va="bottom")
    ax.set_ylim(0, max(counts + [1]) * 1.12)
    ax.set_title(f"objects per class ({stats['images']} images)")
    ax = axes[0, 1]
    buckets = list(stats["box_sizes"]["total"])
    bottom = np.zeros(len(buckets))
    for n in names:
        vals = np.array([stats["box_sizes"]["per_class"][n][b] for b in buckets], dtype=float)
        ax.bar(buckets, vals, bottom=bottom, label=n)
        bottom += vals
    ax.set_title("box sizes (COCO buckets, mosaic pixels)")
    ax.legend()
    panels = [axes[0, 2], axes[1, 0], axes[1, 1], axes[1, 2]]
    for ax, key in zip(panels, CAMERA_KEYS):
        h = stats["camera"][key]
        if h["counts"]:
            edges = np.array(h["edges"])
            ax.stairs(h["counts"], edges, fill=True, alpha=0.7)
            ax.set_xscale("log", base=2)
            ax.xaxis.set_major_formatter(FuncFormatter(
                _exposure_label if key == "exposure_time_s" else lambda v, _: f"{v:.4g}"))
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        else:
            ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
        extra = f", {h['missing']} missing" if h["missing"] else ""
        ax.set_title(f"{key} ({h['distinct']} distinct{extra})")
        ax.set_xlabel(CAMERA_UNITS[key])
    title = f"{stats['dataset']}" + (f" #{stats['split']}" if stats["split"] else "")
    fig.suptitle(title)
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
