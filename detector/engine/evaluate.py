"""COCO-style evaluation with pycocotools: overall, per class, and per camera-parameter bin.

:func:`evaluate_detections` is the pure part: ground truth and detections in, a metrics
dict out. Every AP is pycocotools' (``COCOeval``, IoU thresholds .50:.05:.95, 101 recall
points, 100 detections per image, area "all"); the mean over classes and thresholds is
computed exactly as ``COCOeval.summarize`` does, without its printing.

Boxes marked ``iscrowd`` (VOC ``difficult``) are evaluated the way PASCAL VOC means them: a
detection matched to a difficult box is neither a true nor a false positive, and each box,
difficult or not, matches one detection at most (a second detection on it is a false
positive). They are passed to pycocotools as ordinary boxes (plain IoU, one match) flagged
``ignore`` (:class:`VocDifficultEval`), not as COCO crowd regions, whose IoU is measured
against the detection's own area and which absorb any number of detections. As in COCO, a
detection that overlaps a real box and a difficult one by the threshold takes the real one.

Camera-parameter bins split the images by one setting at a time (``lo <= value < hi``) and
evaluate each subset on its own; this is what stress tests read. A subset (or a class)
without ground truth has ``None`` as its APs.

Inputs:
    ground truth: list of ``{"image_id": int, "boxes": N x 4 (x1, y1, x2, y2, pixels),
        "labels": N (1 car, 2 person, 3 bicycle), "iscrowd": N, "height": int, "width": int}``
    detections: list (same order) of ``{"boxes": K x 4 xyxy, "labels": K, "scores": K}``
    cameras: ``N x 4`` physical settings (``iso``, ``exposure_time_s``, ``f_number``,
        ``focal_length_mm``), or ``None`` (no bins)
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from rawsight_format.atomic import atomic_path
from rawsight_format.camera import CAMERA_KEYS, parse_camera_value

from ..data import CATEGORIES
from ..errors import InputError

#: Default bin edges of each camera setting (values in the setting's own unit).
DEFAULT_BINS: dict[str, tuple[float, ...]] = {
    "iso": (400.0, 1600.0),
    "exposure_time_s": (1 / 500, 1 / 125, 1 / 30),
    "f_number": (4.0, 8.0),
    "focal_length_mm": (24.0, 50.0),
}
METRIC_KEYS = ("map", "map_50", "map_75")


def _fmt_value(key: str, v: float) -> str:
    if key == "exposure_time_s":
        return f"1/{1 / v:.4g}" if v < 1 else f"{v:.4g}"
    return f"{v:g}"


def bin_labels(key: str, edges: Sequence[float]) -> list[tuple[str, float | None, float | None]]:
    """``(label, low, high)`` of the bins the ``edges`` of a setting make.

    >>> [b[0] for b in bin_labels("iso", (400, 1600))]
    ['<400', '400-1600', '1600+']
    >>> [b[0] for b in bin_labels("exposure_time_s", (1 / 500, 1 / 30))]
    ['<1/500 s', '1/500-1/30 s', '1/30 s+']
    """
    unit = {"exposure_time_s": " s", "focal_length_mm": " mm"}.get(key, "")
    pre = "f/" if key == "f_number" else ""
    e = [float(v) for v in edges]
    out: list[tuple[str, float | None, float | None]] = []
    if not e:
        return [("all", None, None)]
    out.append((f"<{pre}{_fmt_value(key, e[0])}{unit}", None, e[0]))
    for lo, hi in zip(e[:-1], e[1:]):
        out.append((f"{pre}{_fmt_value(key, lo)}-{pre}{_fmt_value(key, hi)}{unit}"
                    if pre else f"{_fmt_value(key, lo)}-{_fmt_value(key, hi)}{unit}", lo, hi))
    out.append((f"{pre}{_fmt_value(key, e[-1])}{unit}+", e[-1], None))
    return out


def check_bins(bins: Mapping[str, Sequence[float]] | None) -> dict[str, tuple[float, ...]]:
    """Validate bin edges: known keys, finite, positive, strictly increasing."""
    if bins is None:
        return dict(DEFAULT_BINS)
    out = {}
    for key, edges in bins.items():
        if key not in CAMERA_KEYS:
            raise InputError(f"bins: unknown camera setting {key!r}; use {', '.join(CAMERA_KEYS)}")
        e = tuple(parse_camera_value(v, key, "bins") for v in edges)
        if any(b <= a for a, b in zip(e[:-1], e[1:])):
            raise InputError(f"bins for {key}: edges {list(edges)} must be increasing")
        out[key] = e
    return out


def parse_bins(items: Sequence[str] | None) -> dict[str, tuple[float, ...]]:
    """``["iso=400,1600", ...]`` -> bins (the defaults for keys not given).

    Edges are camera values as everywhere (:func:`rawsight_format.camera.parse_camera_value`),
    so ``exposure_time_s=1/500,1/30`` works, as :func:`bin_labels` prints it.

    >>> parse_bins(["iso=200,800"])["iso"]
    (200.0, 800.0)
    >>> parse_bins(["exposure_time_s=1/500,1/30"])["exposure_time_s"]
    (0.002, 0.03333333333333333)
    """
    bins = dict(DEFAULT_BINS)
    for item in items or ():
        key, sep, vals = item.partition("=")
        if not sep:
            raise InputError(f"--bins {item!r}: expected KEY=EDGE,EDGE,... (e.g. iso=400,1600)")
        edges = [parse_camera_value(v.strip(), key.strip(), f"--bins {item!r}")
                 for v in vals.split(",") if v.strip()]
        bins.update(check_bins({key.strip(): edges}))
    return bins


def _coco_gt(gts: Sequence[Mapping[str, Any]], categories: Mapping[int, str]) -> dict:
    images, anns = [], []
    aid = 1
    for g in gts:
        iid = int(g["image_id"])
        images.append({"id": iid, "width": int(g.get("width", 0)),
                       "height": int(g.get("height", 0))})
        boxes = np.asarray(g["boxes"], dtype=np.float64).reshape(-1, 4)
        labels = np.asarray(g["labels"]).reshape(-1)
        crowd = np.asarray(g.get("iscrowd", np.zeros(len(labels))), dtype=np.int64).reshape(-1)
        for b, lab, c in zip(boxes, labels, crowd):
            w, h = float(b[2] - b[0]), float(b[3] - b[1])
            anns.append({"id": aid, "image_id": iid, "category_id": int(lab),
                         "bbox": [float(b[0]), float(b[1]), w, h], "area": w * h,
                         "iscrowd": 0, "difficult": int(c)})
            aid += 1
    ids = [im["id"] for im in images]
    if len(set(ids)) != len(ids):
        raise ValueError("ground truth image_ids must be unique")
    return {"images": images, "annotations": anns,
            "categories": [{"id": int(k), "name": v} for k, v in categories.items()]}


def _coco_dt(gts: Sequence[Mapping[str, Any]], dets: Sequence[Mapping[str, Any]]) -> list[dict]:
    out = []
    for g, d in zip(gts, dets):
        boxes = np.asarray(d["boxes"], dtype=np.float64).reshape(-1, 4)
        labels = np.asarray(d["labels"]).reshape(-1)
        scores = np.asarray(d["scores"], dtype=np.float64).reshape(-1)
        for b, lab, s in zip(boxes, labels, scores):
            w, h = float(b[2] - b[0]), float(b[3] - b[1])
            out.append({"id": len(out) + 1, "image_id": int(g["image_id"]),
                        "category_id": int(lab), "bbox": [float(b[0]), float(b[1]), w, h],
                        "area": w * h, "score": float(s), "iscrowd": 0})
    return out


def _voc_difficult_eval_class():
    from pycocotools.cocoeval import COCOeval

    class VocDifficultEval(COCOeval):
        """``COCOeval`` whose ground truth flagged ``difficult`` is ignored VOC-style: not a
        crowd region (plain IoU, matched once), and a match to it counts neither way."""

        def _prepare(self):
            super()._prepare()
            for gts in self._gts.values():
                for g in gts:
                    g["ignore"] = int(bool(g.get("difficult", 0)) or bool(g["ignore"]))

    return VocDifficultEval


def _run_cocoeval(gt_dict: dict, dt_list: list[dict], img_ids: Sequence[int] | None = None):
    """A finished ``COCOeval`` (evaluate + accumulate), pycocotools' printing swallowed."""
    from pycocotools.coco import COCO

    COCOeval = _voc_difficult_eval_class()

    with contextlib.redirect_stdout(io.StringIO()):
        gt = COCO()
        gt.dataset = gt_dict
        gt.createIndex()
        dt = COCO()  # built directly: COCO.loadRes fails on an empty result list
        dt.dataset = {"images": gt_dict["images"], "categories": gt_dict["categories"],
                      "annotations": [dict(a) for a in dt_list]}
        dt.createIndex()
        ev = COCOeval(gt, dt, iouType="bbox")
        if img_ids is not None:
            ev.params.imgIds = sorted(int(i) for i in img_ids)
        ev.evaluate()
        ev.accumulate()
    return ev


def _mean_valid(s: np.ndarray) -> float | None:
    v = s[s > -1]
    return float(np.mean(v)) if v.size else None


def _summarise(ev, k: int | None = None) -> dict[str, float | None]:
    """mAP@[.5:.95], @0.5, @0.75 (area all, 100 detections) like ``COCOeval.summarize``;
    ``k``: one category's index instead of the mean over categories."""
    p = ev.params
    prec = ev.eval["precision"]  # T x R x K x A x M
    a = p.areaRngLbl.index("all")
    m = p.maxDets.index(100) if 100 in p.maxDets else len(p.maxDets) - 1
    s = prec[:, :, :, a, m] if k is None else prec[:, :, k:k + 1, a, m]
    t50 = int(np.argmin(np.abs(p.iouThrs - 0.5)))
    t75 = int(np.argmin(np.abs(p.iouThrs - 0.75)))
    return {"map": _mean_valid(s), "map_50": _mean_valid(s[t50]), "map_75": _mean_valid(s[t75])}


def _block(ev, categories: Mapping[int, str], gt_dict: dict, img_ids: set[int]) -> dict:
    anns = [a for a in gt_dict["annotations"] if a["image_id"] in img_ids]
    out = dict(_summarise(ev))
    out["images"] = len(img_ids)
    out["objects"] = sum(1 for a in anns if not a["difficult"])
    per_class = {}
    for k, cat in enumerate(ev.params.catIds):
        d = _summarise(ev, k)
        d["objects"] = sum(1 for a in anns if a["category_id"] == cat and not a["difficult"])
        per_class[categories.get(cat, str(cat))] = d
    out["per_class"] = per_class
    return out


def evaluate_detections(ground_truth: Sequence[Mapping[str, Any]],
                        detections: Sequence[Mapping[str, Any]], *,
                        cameras: np.ndarray | None = None,
                        bins: Mapping[str, Sequence[float]] | None = None,
                        categories: Mapping[int, str] = CATEGORIES,
                        return_coco: bool = False) -> dict:
    """COCO metrics of ``detections`` against ``ground_truth`` (see the module doc).

    Returns ``{"overall": {map, map_50, map_75, images, objects, per_class: {name: {...}}},
    "per_bin": {setting: [{label, low, high, images, objects, map, map_50, map_75,
    per_class}]}, "settings": {...}}`` (plus ``"_cocoeval"`` with ``return_coco``).
    """
    if len(ground_truth) != len(detections):
        raise ValueError(f"{len(ground_truth)} ground-truth images but {len(detections)} "
                         "detection lists")
    bins = check_bins(bins)
    gt_dict = _coco_gt(ground_truth, categories)
    dt_list = _coco_dt(ground_truth, detections)
    all_ids = [int(g["image_id"]) for g in ground_truth]
    ev = _run_cocoeval(gt_dict, dt_list)
    result: dict[str, Any] = {"overall": _block(ev, categories, gt_dict, set(all_ids))}
    result["per_class"] = result["overall"].pop("per_class")
    per_bin: dict[str, list] = {}
    if cameras is not None:
        cameras = np.asarray(cameras, dtype=np.float64).reshape(-1, 4)
        if len(cameras) != len(all_ids):
            raise ValueError(f"{len(all_ids)} images but {len(cameras)} camera rows")
        for key, edges in bins.items():
            col = cameras[:, CAMERA_KEYS.index(key)]
            rows = []
            for label, lo, hi in bin_labels(key, edges):
                sel = np.ones(len(col), dtype=bool)
                if lo is not None:
                    sel &= col >= lo
                if hi is not None:
                    sel &= col < hi
                ids = [i for i, s in zip(all_ids, sel) if s]
                entry: dict[str, Any] = {"label": label, "low": lo, "high": hi}
                if ids:
                    entry.update(_block(_run_cocoeval(gt_dict, dt_list, ids), categories,
                                        gt_dict, set(ids)))
                else:
                    entry.update({k: None for k in METRIC_KEYS}, images=0, objects=0,
                                 per_class={})
                rows.append(entry)
            per_bin[key] = rows
    result["per_bin"] = per_bin
    result["settings"] = {"iou_thresholds": [float(v) for v in ev.params.iouThrs],
                          "max_detections": 100, "area": "all", "tool": "pycocotools",
                          "bins": {k: list(v) for k, v in bins.items()}}
    if return_coco:
        result["_cocoeval"] = ev
    return result


def match_detections(ground_truth: Sequence[Mapping[str, Any]],
                     detections: Sequence[Mapping[str, Any]], *, iou_threshold: float = 0.5,
                     categories: Mapping[int, str] = CATEGORIES) -> list[dict[str, list]]:
    """Which detection is a true or false positive, and which box is missed, at one IoU.

    The matching is pycocotools' (the run behind the APs of :func:`evaluate_detections`,
    same inputs, VOC difficult boxes as in the module doc): per class, detections by
    decreasing score each take the free box of highest IoU >= ``iou_threshold`` (one of
    0.50, 0.55, ..., 0.95), a real box before a difficult one, at most 100 per class and
    image. Returns one dict per image (the input order): ``"detections"``: per detection
    ``{"status": "tp" | "fp" | "difficult" (took a difficult box: counts neither way) |
    "unscored" (beyond 100 per class), "match": index of the box it took or None}``;
    ``"ground_truth"``: per box ``{"status": "matched" | "missed" | "difficult", "match":
    index of the detection that took it or None}``.

    >>> gt = [{"image_id": 1, "boxes": [[0, 0, 10, 10], [20, 0, 30, 10]], "labels": [1, 1],
    ...        "iscrowd": [0, 0]}]
    >>> dt = [{"boxes": [[1, 0, 10, 10], [40, 0, 50, 10]], "labels": [1, 1],
    ...        "scores": [0.9, 0.8]}]
    >>> m = match_detections(gt, dt)[0]
    >>> [d["status"] for d in m["detections"]], [g["status"] for g in m["ground_truth"]]
    (['tp', 'fp'], ['matched', 'missed'])
    """
    if len(ground_truth) != len(detections):
        raise ValueError(f"{len(ground_truth)} ground-truth images but {len(detections)} "
                         "detection lists")
    gt_dict = _coco_gt(ground_truth, categories)
    dt_list = _coco_dt(ground_truth, detections)
    ev = _run_cocoeval(gt_dict, dt_list)
    hits = np.flatnonzero(np.isclose(ev.params.iouThrs, iou_threshold))
    if not hits.size:
        raise InputError(f"IoU threshold {iou_threshold} is not one of pycocotools' "
                         f"{', '.join(f'{t:.2f}' for t in ev.params.iouThrs)}")
    t = int(hits[0])
    where: dict[int, tuple[int, int]] = {}  # annotation id -> (image index, position)
    row = {int(g["image_id"]): k for k, g in enumerate(ground_truth)}
    out: list[dict[str, list]] = [{"detections": [], "ground_truth": []} for _ in ground_truth]
    for a in gt_dict["annotations"]:
        k = row[a["image_id"]]
        where[a["id"]] = (k, len(out[k]["ground_truth"]))
        out[k]["ground_truth"].append({"status": "difficult" if a["difficult"] else "missed",
                                       "match": None})
    dt_where: dict[int, tuple[int, int]] = {}
    for d in dt_list:
        k = row[d["image_id"]]
        dt_where[d["id"]] = (k, len(out[k]["detections"]))
        out[k]["detections"].append({"status": "unscored", "match": None})
    a_all = ev.params.areaRngLbl.index("all")
    n_area, n_img = len(ev.params.areaRng), len(ev.params.imgIds)
    for c in range(len(ev.params.catIds)):
        for i in range(n_img):
            e = ev.evalImgs[(c * n_area + a_all) * n_img + i]
            if e is None:
                continue
            for j, did in enumerate(e["dtIds"]):
                k, pos = dt_where[did]
                gid = int(e["dtMatches"][t, j])
                d = out[k]["detections"][pos]
                d["status"] = ("fp" if gid == 0 else
                               "difficult" if e["dtIgnore"][t, j] else "tp")
                if gid:
                    gk, gpos = where[gid]
                    d["match"] = gpos
                    g = out[gk]["ground_truth"][gpos]
                    g["match"] = pos
                    if g["status"] == "missed":
                        g["status"] = "matched"
    return out


def plot_precision_recall(ev, path: str | Path, *, categories: Mapping[int, str] = CATEGORIES,
                          title: str = "") -> Path:
    """Precision-recall curves at IoU 0.5 and 0.75 per class (pycocotools' interpolated
    precision, area all, 100 detections) to a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = ev.params
    prec = ev.eval["precision"]
    a = p.areaRngLbl.index("all")
    m = len(p.maxDets) - 1
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, thr in zip(axes, (0.5, 0.75)):
        t = int(np.argmin(np.abs(p.iouThrs - thr)))
        for k, cat in enumerate(p.catIds):
            curve = prec[t, :, k, a, m]
            if (curve < 0).all():
                continue
            ap = float(np.mean(curve[curve > -1]))
            ax.plot(p.recThrs, np.clip(curve, 0, None),
                    label=f"{categories.get(cat, cat)} (AP {ap:.3f})")
        ax.set_xlabel("recall")
        ax.set_title(f"IoU {thr:.2f}")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8)
    axes[0].set_ylabel("precision")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    try:
        with atomic_path(path, suffix=".tmp.png") as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path


def run_inference(model, dataset, *, device=None, batch_size: int = 4, workers: int = 0,
                  progress: bool = False, desc: str = "evaluate"
                  ) -> tuple[list[dict], list[dict], np.ndarray]:
    """Detections of ``model`` on every item of ``dataset`` (canonical-dataset API).

    Returns ``(ground_truth, detections, cameras)`` in the input format of
    :func:`evaluate_detections` (numpy arrays, boxes in the model's input pixels).
    """
    import torch
    from torch.utils.data import DataLoader
    from rawsight_format.progress import progress_bar

    from ..data.dataset import collate

    device = device or next(model.parameters()).device
    # its own generator: a DataLoader without one draws its base seed from torch's global
    # RNG, so validating during training would change the training run's later samples
    loader = DataLoader(dataset, batch_size=batch_size, shuffle=False, num_workers=workers,
                        collate_fn=collate, generator=torch.Generator().manual_seed(0))
    gts, dets, cams = [], [], []
    for images, targets, cameras in progress_bar(loader, desc=desc, unit="batch",
                                                    disable=not progress, leave=False):
        out = model.detect([im.to(device) for im in images], cameras.to(device))
        for im, t, d in zip(images, targets, out):
            gts.append({"image_id": int(t["image_id"]), "boxes": t["boxes"].numpy(),
                        "labels": t["labels"].numpy(), "iscrowd": t["iscrowd"].numpy(),
                        "height": int(im.shape[-2]), "width": int(im.shape[-1])})
            dets.append({k: d[k].detach().cpu().numpy() for k in ("boxes", "labels", "scores")})
        cams.append(cameras.numpy().astype(np.float64))
    cam = np.concatenate(cams) if cams else np.zeros((0, 4))
    return gts, dets, cam


def evaluate_model(model, dataset, *, out_dir: str | Path | None = None, device=None,
                   batch_size: int = 4, workers: int = 0, bins=None, progress: bool = False,
                   extra: Mapping[str, Any] | None = None) -> dict:
    """Run ``model`` over ``dataset`` and compute :func:`evaluate_detections`.

    With ``out_dir``: writes ``metrics.json`` and ``precision_recall.png`` there.
    """
    gts, dets, cams = run_inference(model, dataset, device=device, batch_size=batch_size,
                                    workers=workers, progress=progress)
    return score_detections(gts, dets, cams, out_dir=out_dir, bins=bins, extra=extra)


def score_detections(gts, dets, cams, *, out_dir: str | Path | None = None, bins=None,
                     extra: Mapping[str, Any] | None = None) -> dict:
    """:func:`evaluate_detections` of :func:`run_inference`'s output, ``extra`` merged in
    front; with ``out_dir``: writes ``metrics.json`` and ``precision_recall.png`` there."""
    metrics = evaluate_detections(gts, dets, cameras=cams, bins=bins, return_coco=True)
    ev = metrics.pop("_cocoeval")
    if extra:
        metrics = {**dict(extra), **metrics}
    if out_dir is not None:
        from rawsight_format.jsonio import write_report_json

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        write_report_json(out_dir / "metrics.json", metrics)
        plot_precision_recall(ev, out_dir / "precision_recall.png",
                              title=str(metrics.get("model", "")))
        metrics["files"] = {"metrics": str(out_dir / "metrics.json"),
                            "precision_recall": str(out_dir / "precision_recall.png")}
    return metrics


def _f(v: float | None) -> str:
    return "   -  " if v is None else f"{v:6.3f}"


def format_metrics(metrics: Mapping[str, Any]) -> str:
    """A plain-text table: overall, per class, per camera-parameter bin."""
    lines = [f"{'':24s} {'mAP@.5':>6s} {'mAP@.75':>7s} {'mAP':>6s} {'images':>6s} {'objects':>7s}"]
    o = metrics["overall"]
    lines.append(f"{'all':24s} {_f(o['map_50'])} {_f(o['map_75']):>7s} {_f(o['map'])} "
                 f"{o['images']:6d} {o['objects']:7d}")
    for name, c in metrics["per_class"].items():
        lines.append(f"{'  ' + name:24s} {_f(c['map_50'])} {_f(c['map_75']):>7s} "
                     f"{_f(c['map'])} {'':6s} {c['objects']:7d}")
    for key, rows in metrics.get("per_bin", {}).items():
        lines.append(f"{key}:")
        for r in rows:
            lines.append(f"{'  ' + r['label']:24s} {_f(r['map_50'])} {_f(r['map_75']):>7s} "
                         f"{_f(r['map'])} {r['images']:6d} {r['objects']:7d}")
    return "\n".join(lines)
