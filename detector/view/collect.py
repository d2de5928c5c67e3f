"""What ``detector view`` shows: a canonical dataset's items and, optionally, predictions.

Reads only the canonical format (``manifest.json``, ``splits/NAME.txt``, ``meta/ID.json``,
``annotations/ID.xml``; :mod:`rawsight_format`) and what ``detector predict`` writes (one
``NAME.json`` per image and the ``predictions.json`` index; boxes ``[x1, y1, x2, y2]`` in
mosaic pixels, exclusive right and bottom edges, the same frame as the VOC boxes), so a
synthetic dataset and PASCAL RAW prepared by ``detector prepare`` view the same way.

Detections are matched to the ground truth by :func:`detector.engine.evaluate.match_detections`
(pycocotools' matching at IoU 0.5, VOC difficult boxes counting neither way), the same run
that gives the APs of ``detector evaluate``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rawsight_format.camera import CAMERA_KEYS, is_camera_value, parse_camera_value
from rawsight_format.folder import read_item_meta
from rawsight_format.jsonio import read_json
from rawsight_format.manifest import read_id_list, read_manifest
from rawsight_format.schema import CATEGORIES, CATEGORY_IDS, check_id, inside
from rawsight_format.voc import read_voc

from ..errors import InputError

#: IoU at which a detection counts as a true positive on the page.
VIEW_IOU = 0.5
NOT_RECORDED = "not recorded"


@dataclass
class ViewItem:
    """One dataset item as the page shows it. Boxes ``[x1, y1, x2, y2]`` in mosaic pixels."""

    id: str
    meta: dict[str, Any]
    raw_path: Path
    rgb_path: Path | None
    splits: list[str]
    ground_truth: list[dict[str, Any]]          # label, box, difficult, truncated, occluded
    detections: list[dict[str, Any]] | None = None   # label, category_id, score, box
    prediction_file: str | None = None


@dataclass
class Predictions:
    """What was read from a ``detector predict`` output (and optionally its evaluation)."""

    records: dict[str, dict[str, Any]] = field(default_factory=dict)  # item id -> record
    where: dict[str, str] = field(default_factory=dict)               # item id -> its file
    metrics: dict[str, Any] | None = None      # metrics.json of ``detector evaluate``
    metrics_path: Path | None = None
    pr_curve: Path | None = None               # its precision_recall.png
    problems: list[str] = field(default_factory=list)


def _splits_of(root: Path, manifest: dict) -> dict[str, set[str]]:
    names = manifest.get("splits") or {}
    out = {}
    for name in sorted(names):
        out[name] = set(read_id_list(root / "splits" / f"{check_id(name, 'split name')}.txt"))
    return out


def _ground_truth(root: Path, item_id: str, meta: dict) -> list[dict[str, Any]]:
    rel = meta.get("annotation_file") or f"annotations/{item_id}.xml"
    path = inside(root, rel, str(root / "meta" / f"{item_id}.json"))
    ann = read_voc(path)
    if (ann.width, ann.height) != (meta["width"], meta["height"]):
        raise InputError(f"{path}: <size> {ann.width} x {ann.height} differs from the "
                         f"mosaic's {meta['width']} x {meta['height']}")
    return [{"label": o.name, "box": [float(v) for v in o.box], "difficult": o.difficult,
             "truncated": o.truncated, "occluded": o.occluded} for o in ann.objects]


def read_dataset(root: str | os.PathLike, split: str | None = None
                 ) -> tuple[list[ViewItem], list[str]]:
    """Every item of the dataset (or of one split) with its splits, meta and VOC boxes.

    Returns ``(items, problems)``: an item whose meta or annotation is bad is left out and
    its one-sentence problem kept; a bad manifest or split file raises :class:`InputError`.
    """
    root = Path(root)
    manifest = read_manifest(root)
    splits = _splits_of(root, manifest)
    ids = list(manifest["ids"])
    if split is not None:
        if split not in splits:
            raise InputError(f"{root}: no split {split!r} (splits here: "
                             f"{', '.join(splits) or 'none'})")
        ids = [i for i in ids if i in splits[split]]
    items, problems = [], []
    for item_id in ids:
        try:
            meta, raw_path, rgb_path = read_item_meta(root, item_id)
            gt = _ground_truth(root, item_id, meta)
        except InputError as exc:
            problems.append(str(exc))
            continue
        items.append(ViewItem(id=item_id, meta=meta, raw_path=raw_path, rgb_path=rgb_path,
                              splits=[s for s, members in splits.items() if item_id in members],
                              ground_truth=gt))
    return items, problems


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_prediction_record(record: Any, where: str) -> dict[str, Any]:
    """A ``detector predict`` per-image record, checked: ``{"id", "image_size",
    "detections": [{label, category_id, score, box}], ...}``; :class:`InputError` naming
    ``where`` otherwise."""
    if not isinstance(record, dict) or not isinstance(record.get("detections"), list):
        raise InputError(f"{where}: not a detector predict record (no 'detections' list)")
    info = record.get("info") if isinstance(record.get("info"), dict) else {}
    item_id = info.get("id")
    if item_id is None and isinstance(record.get("source"), str) and ":" in record["source"]:
        item_id = record["source"].rsplit(":", 1)[1]
    if item_id is None:
        raise InputError(f"{where}: the record names no dataset item (predict it on a "
                         "dataset folder, not on a raw file)")
    check_id(item_id, where)
    dets = []
    for k, d in enumerate(record["detections"]):
        what = f"{where}: detection {k + 1}"
        if not isinstance(d, dict):
            raise InputError(f"{what}: not an object")
        box = d.get("box")
        if not (isinstance(box, list) and len(box) == 4 and all(_finite(v) for v in box)):
            raise InputError(f"{what}: box {box!r} is not 4 finite numbers")
        cat = d.get("category_id", CATEGORY_IDS.get(d.get("label")))
        if cat not in CATEGORIES:
            raise InputError(f"{what}: category {cat!r} is none of "
                             f"{', '.join(f'{k} {v}' for k, v in CATEGORIES.items())}")
        if not (_finite(d.get("score")) and 0 <= d["score"] <= 1):
            raise InputError(f"{what}: score {d.get('score')!r} is not a number in [0, 1]")
        dets.append({"label": CATEGORIES[cat], "category_id": int(cat),
                     "score": float(d["score"]), "box": [float(v) for v in box]})
    return {**record, "id": item_id, "detections": dets}


def _record_files(folder: Path, index: Any, where: Path) -> list[Path]:
    """The per-image files a ``predictions.json`` lists, looked for beside it."""
    if not isinstance(index, dict) or not isinstance(index.get("written"), list):
        raise InputError(f"{where}: not a detector predict index (no 'written' list)")
    files = []
    for w in index["written"]:
        name = Path(str(w.get("json", ""))).name if isinstance(w, dict) else ""
        if not name.endswith(".json") or name == "predictions.json":
            raise InputError(f"{where}: entry {w!r} names no per-image JSON file")
        files.append(folder / name)
    return files


def _evaluation_of(folder: Path) -> Path | None:
    """``eval/metrics.json`` of a run folder (``detector evaluate``'s), if there."""
    path = folder / "eval" / "metrics.json"
    return path if path.is_file() else None


def read_predictions(path: str | os.PathLike, metrics: str | os.PathLike | None = None
                     ) -> Predictions:
    """Records of a ``detector predict`` output, keyed by dataset item id.

    ``path``: the output folder (its ``predictions.json`` lists the per-image files), that
    index file, one per-image ``NAME.json``, or a run folder holding ``predictions/`` (and
    ``eval/metrics.json``, taken as ``metrics`` when that is not given). ``metrics``: a
    ``detector evaluate`` ``metrics.json`` (or its folder); its ``precision_recall.png``
    beside it is the page's curve. A bad per-image file is a problem, the others are read.
    """
    path = Path(path)
    pred = Predictions()
    if path.is_dir() and not (path / "predictions.json").is_file() \
            and (path / "predictions" / "predictions.json").is_file():
        metrics = metrics if metrics is not None else _evaluation_of(path)
        path = path / "predictions"
    if path.is_dir():
        path = path / "predictions.json"
    data = read_json(path, "predictions file")
    if isinstance(data, dict) and "written" in data:
        files = _record_files(path.parent, data, path)
        records = []
        for f in files:
            try:
                records.append((f, read_json(f, "predict record")))
            except InputError as exc:
                pred.problems.append(str(exc))
    else:
        records = [(path, data)]
    for f, rec in records:
        try:
            r = check_prediction_record(rec, str(f))
        except InputError as exc:
            pred.problems.append(str(exc))
            continue
        if r["id"] in pred.records:
            pred.problems.append(f"{f}: a second record for item {r['id']} (first in "
                                 f"{pred.where[r['id']]}); this one is left out")
            continue
        pred.records[r["id"]], pred.where[r["id"]] = r, str(f)
    if metrics is not None:
        mp = Path(metrics)
        mp = mp / "metrics.json" if mp.is_dir() else mp
        m = read_json(mp, "detector evaluate metrics file")
        if not (isinstance(m, dict) and isinstance(m.get("per_class"), dict)
                and isinstance(m.get("overall"), dict)):
            raise InputError(f"{mp}: not a detector evaluate metrics file (no 'overall' and "
                             "'per_class')")
        pred.metrics, pred.metrics_path = m, mp
        png = mp.parent / "precision_recall.png"
        pred.pr_curve = png if png.is_file() else None
    return pred


def _other_dataset(record: dict, root: Path) -> Path | None:
    """The dataset folder a record names when it exists and is not ``root``, else None."""
    info = record.get("info") if isinstance(record.get("info"), dict) else {}
    named = info.get("dataset")
    if not isinstance(named, str) or not (Path(named) / "manifest.json").is_file():
        return None  # moved, or predicted elsewhere: go by the id and the image size
    return None if Path(named).resolve() == root.resolve() else Path(named)


def attach_predictions(items: list[ViewItem], pred: Predictions, root: str | os.PathLike
                       ) -> list[str]:
    """Give each item of dataset ``root`` its detections; returns problems (records for
    unknown items, of another existing dataset, or whose image size is not the item's)."""
    by_id = {it.id: it for it in items}
    problems = []
    for item_id, rec in pred.records.items():
        it = by_id.get(item_id)
        where = pred.where[item_id]
        if it is None:
            problems.append(f"{where}: item {item_id} is not among the items shown")
            continue
        other = _other_dataset(rec, Path(root))
        if other is not None:
            problems.append(f"{where}: predicted on {other}, not on {root}; left out")
            continue
        size = rec.get("image_size")
        want = [it.meta["height"], it.meta["width"]]
        if size is not None and list(size) != want:
            problems.append(f"{where}: image_size {size} differs from {item_id}'s "
                            f"{want[0]} x {want[1]} mosaic; its detections are left out")
            continue
        it.detections, it.prediction_file = rec["detections"], where
    return problems


def coco_inputs(items: list[ViewItem]) -> tuple[list[dict], list[dict], list[ViewItem]]:
    """Ground truth and detections of the items that have predictions, in the input format
    of :func:`detector.engine.evaluate.evaluate_detections` (image ids from 1)."""
    scored = [it for it in items if it.detections is not None]
    gts, dets = [], []
    for k, it in enumerate(scored):
        gts.append({"image_id": k + 1, "height": it.meta["height"], "width": it.meta["width"],
                    "boxes": [g["box"] for g in it.ground_truth],
                    "labels": [CATEGORY_IDS[g["label"]] for g in it.ground_truth],
                    "iscrowd": [int(g["difficult"]) for g in it.ground_truth]})
        dets.append({"boxes": [d["box"] for d in it.detections],
                     "labels": [d["category_id"] for d in it.detections],
                     "scores": [d["score"] for d in it.detections]})
    return gts, dets, scored


def match_items(items: list[ViewItem]) -> None:
    """Set ``status`` (and ``match``) on every box of the items that have predictions:
    detections ``tp`` / ``fp`` / ``difficult`` / ``unscored``, ground truth ``matched`` /
    ``missed`` / ``difficult``, at IoU :data:`VIEW_IOU`."""
    from ..engine.evaluate import match_detections

    gts, dets, scored = coco_inputs(items)
    if not scored:
        return
    for it, m in zip(scored, match_detections(gts, dets, iou_threshold=VIEW_IOU)):
        for d, s in zip(it.detections, m["detections"]):
            d.update(s)
        for g, s in zip(it.ground_truth, m["ground_truth"]):
            g.update(s)


def camera_of(meta: dict) -> dict[str, float | None]:
    """The four camera settings of a meta record as floats (None where not recorded)."""
    cam = meta.get("camera") if isinstance(meta.get("camera"), dict) else {}
    return {k: parse_camera_value(cam[k], k) if is_camera_value(cam.get(k)) else None
            for k in CAMERA_KEYS}


def lighting_of(meta: dict) -> str:
    """``meta.scene.lighting`` (synth: day, overcast, dusk, night, ...) or ``meta.lighting``;
    ``not recorded`` otherwise (PASCAL RAW)."""
    scene = meta.get("scene") if isinstance(meta.get("scene"), dict) else {}
    v = scene.get("lighting", meta.get("lighting"))
    return str(v) if isinstance(v, str) and v else NOT_RECORDED
