"""``detector view``'s output: ``index.html`` (one self-contained page) and its pictures.

``OUT/images/ID.png``: the item's display picture at its own size (the dataset's
``rgb/ID.png``, or a display rendering of the raw mosaic,
:func:`detector.engine.predict.display_from_mosaic`); ``OUT/thumbs/ID.png``: at most
:data:`THUMB_MAX_SIDE` pixels a side; ``OUT/precision_recall.png`` with predictions. The
page's CSS, script and data are inline (no server, no network); boxes are drawn by the
page over the pictures, so they can be switched and filtered. Every file is written under
a temporary name and renamed; ``index.html`` comes last.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from rawsight_format.atomic import atomic_write_bytes, atomic_write_text
from rawsight_format.camera import CAMERA_KEYS
from rawsight_format.folder import png_bytes
from rawsight_format.schema import CATEGORIES

from ..errors import InputError
from .collect import (
    NOT_RECORDED,
    VIEW_IOU,
    Predictions,
    ViewItem,
    attach_predictions,
    camera_of,
    coco_inputs,
    lighting_of,
    match_items,
    read_dataset,
    read_predictions,
)

THUMB_MAX_SIDE = 320
DATA_MARK = "/*RAWSIGHT_VIEW_DATA*/"
#: Camera settings the page filters by, in its filter bar's order.
FILTER_KEYS = ("iso", "exposure_time_s", "f_number", "focal_length_mm")


def display_image(item: ViewItem) -> np.ndarray:
    """``H x W x 3`` uint8 picture of an item: its ``rgb/ID.png``, else the raw mosaic
    rendered for display (grey world, sRGB curve; not a colour-accurate ISP)."""
    from PIL import Image, UnidentifiedImageError

    h, w = item.meta["height"], item.meta["width"]
    if item.rgb_path is not None and item.rgb_path.is_file():
        try:
            with Image.open(item.rgb_path) as im:
                arr = np.array(im.convert("RGB"))
        except (OSError, UnidentifiedImageError, ValueError) as exc:
            raise InputError(f"{item.rgb_path}: cannot be read as an image ({exc})") from None
        if arr.shape[:2] != (h, w):
            raise InputError(f"{item.rgb_path}: {arr.shape[1]} x {arr.shape[0]} differs from "
                             f"the mosaic's {w} x {h}")
        return arr
    from ..data.dataset import read_raw_array  # imports torch: only when needed
    from ..engine.predict import display_from_mosaic

    raw = read_raw_array(item.raw_path, expect=(h, w)).astype(np.float32)
    black, white = float(item.meta["black_level"]), float(item.meta["white_level"])
    mosaic = (raw - np.float32(black)) / np.float32(white - black)
    if not np.isfinite(mosaic).all():
        raise InputError(f"{item.raw_path}: raw data holds NaN or infinite values")
    return display_from_mosaic(np.clip(mosaic, 0.0, 1.0))


def write_pictures(item: ViewItem, out_dir: Path) -> tuple[str, str]:
    """Write ``images/ID.png`` and ``thumbs/ID.png``; returns their paths relative to
    ``out_dir``."""
    from PIL import Image

    arr = display_image(item)
    image_rel, thumb_rel = f"images/{item.id}.png", f"thumbs/{item.id}.png"
    atomic_write_bytes(out_dir / image_rel, png_bytes(arr))
    h, w = arr.shape[:2]
    k = min(1.0, THUMB_MAX_SIDE / max(h, w))
    thumb = Image.fromarray(arr)
    if k < 1.0:
        thumb = thumb.resize((max(1, round(w * k)), max(1, round(h * k))), Image.LANCZOS)
    atomic_write_bytes(out_dir / thumb_rel, png_bytes(np.asarray(thumb)))
    return image_rel, thumb_rel


def _bin_label(key: str, value: float | None) -> str:
    from ..engine.evaluate import DEFAULT_BINS, bin_labels

    if value is None:
        return NOT_RECORDED
    for label, lo, hi in bin_labels(key, DEFAULT_BINS[key]):
        if (lo is None or value >= lo) and (hi is None or value < hi):
            return label
    return NOT_RECORDED  # pragma: no cover - the bins cover every positive value


def item_record(item: ViewItem, image_rel: str, thumb_rel: str) -> dict[str, Any]:
    """What the page's script knows of one item (boxes, counts, filter values, meta)."""
    from ..engine.predict import format_camera

    camera = camera_of(item.meta)
    dets = item.detections
    counts = None
    if dets is not None:
        counts = {"tp": sum(d["status"] == "tp" for d in dets),
                  "fp": sum(d["status"] == "fp" for d in dets),
                  "missed": sum(g["status"] == "missed" for g in item.ground_truth)}
    classes = sorted({g["label"] for g in item.ground_truth}
                     | {d["label"] for d in dets or ()})
    return {
        "id": item.id, "width": item.meta["width"], "height": item.meta["height"],
        "image": image_rel, "thumb": thumb_rel,
        "rendering": "rgb" if item.rgb_path is not None and item.rgb_path.is_file()
        else "mosaic",
        "camera": camera, "camera_text": format_camera({k: v for k, v in camera.items()
                                                         if v is not None}),
        "lighting": lighting_of(item.meta), "splits": item.splits, "classes": classes,
        "bins": {k: _bin_label(k, camera[k]) for k in FILTER_KEYS},
        "ground_truth": item.ground_truth, "detections": dets, "counts": counts,
        "has_errors": bool(counts and (counts["fp"] or counts["missed"])),
        "prediction_file": item.prediction_file, "meta": item.meta,
    }


def _ap_rows(per_class: dict, overall: dict) -> list[dict[str, Any]]:
    rows = [{"name": "all", "map_50": overall.get("map_50"), "map": overall.get("map"),
             "objects": overall.get("objects")}]
    rows += [{"name": name, "map_50": c.get("map_50"), "map": c.get("map"),
              "objects": c.get("objects")} for name, c in per_class.items()]
    return rows


def metrics_block(items: Sequence[ViewItem], pred: Predictions, out_dir: Path
                  ) -> dict[str, Any]:
    """Per-class AP and the PR curve for the page's top: ``detector evaluate``'s (when its
    metrics were given), else pycocotools' on the detections the predict files hold."""
    from ..engine.evaluate import evaluate_detections, plot_precision_recall

    pr = out_dir / "precision_recall.png"
    if pred.metrics is not None:
        if pred.pr_curve is not None:
            atomic_write_bytes(pr, pred.pr_curve.read_bytes())
        m = pred.metrics
        return {"note": f"from detector evaluate ({pred.metrics_path}): "
                        f"{m['overall'].get('images')} images, every detection scored",
                "rows": _ap_rows(m["per_class"], m["overall"]),
                "pr_curve": pr.name if pred.pr_curve is not None else None}
    gts, dets, scored = coco_inputs(list(items))
    if not scored:
        return {"note": "no prediction record matches an item shown", "rows": [],
                "pr_curve": None}
    m = evaluate_detections(gts, dets, return_coco=True)
    plot_precision_recall(m.pop("_cocoeval"), pr, title="detections of the predict files")
    thresholds = sorted({float(pred.records[it.id].get("score_thresh") or 0.0)
                         for it in scored})
    return {"note": f"pycocotools on the {len(scored)} images with predictions, only the "
                    f"detections the predict files kept (score >= "
                    f"{', '.join(f'{t:g}' for t in thresholds)}); detector evaluate, which "
                    "scores every detection, gives higher AP",
            "rows": _ap_rows(m["per_class"], m["overall"]), "pr_curve": pr.name}


def _filter_options(records: Sequence[dict]) -> dict[str, list[str]]:
    from ..engine.evaluate import DEFAULT_BINS, bin_labels

    out: dict[str, list[str]] = {
        "split": sorted({s for r in records for s in r["splits"]}),
        "class": [c for c in CATEGORIES.values() if any(c in r["classes"] for r in records)],
        "lighting": sorted({r["lighting"] for r in records}),
    }
    for key in FILTER_KEYS:
        present = {r["bins"][key] for r in records}
        out[key] = [b[0] for b in bin_labels(key, DEFAULT_BINS[key]) if b[0] in present]
        if NOT_RECORDED in present:
            out[key].append(NOT_RECORDED)
    return out


def render_html(data: dict[str, Any]) -> str:
    """The page: the packaged template with ``data`` inlined as JSON (``<``, ``>`` and
    ``&`` escaped, so no string in the data can close the script element)."""
    template = resources.files("detector.view").joinpath("template.html").read_text("utf-8")
    if DATA_MARK not in template:  # pragma: no cover - a broken install
        raise InputError("detector/view/template.html has no data mark; reinstall rawsight")
    text = json.dumps(data, sort_keys=True, allow_nan=False, separators=(",", ":"))
    text = text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    return template.replace(DATA_MARK, text)


def write_view(dataset: str | os.PathLike, out_dir: str | os.PathLike, *,
               predictions: str | os.PathLike | None = None,
               metrics: str | os.PathLike | None = None, split: str | None = None,
               progress: bool = False) -> dict[str, Any]:
    """Write ``out_dir/index.html`` and its pictures for a canonical dataset (see the module
    doc). Returns ``{"index": path, "items": n, "with_predictions": n, "problems": [...]}``;
    a bad item or prediction record is a problem (listed on the page too), the rest is shown.
    """
    from tqdm import tqdm

    dataset, out_dir = Path(dataset), Path(out_dir)
    items, problems = read_dataset(dataset, split)
    pred = read_predictions(predictions, metrics) if predictions is not None else None
    if pred is not None:
        problems += pred.problems + attach_predictions(items, pred, dataset)
        match_items(items)
    out_dir.mkdir(parents=True, exist_ok=True)
    records = []
    for item in tqdm(items, desc="view", disable=not progress):
        try:
            image_rel, thumb_rel = write_pictures(item, out_dir)
        except InputError as exc:
            problems.append(str(exc))
            continue
        records.append(item_record(item, image_rel, thumb_rel))
    data = {
        "title": f"{dataset.name or dataset}" + (f" #{split}" if split else ""),
        "dataset": str(dataset), "predictions": str(predictions) if predictions else None,
        "iou": VIEW_IOU, "categories": list(CATEGORIES.values()),
        "camera_keys": list(CAMERA_KEYS), "filters": _filter_options(records),
        "metrics": metrics_block(items, pred, out_dir) if pred is not None else None,
        "items": records, "problems": problems,
    }
    index = atomic_write_text(out_dir / "index.html", render_html(data))
    return {"index": str(index), "items": len(records), "problems": problems,
            "with_predictions": sum(r["detections"] is not None for r in records)}
