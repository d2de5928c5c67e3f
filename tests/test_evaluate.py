"""Evaluation: pycocotools' numbers, hand-made cases, bins, files, the CLI."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from detector.engine.evaluate import bin_labels, evaluate_detections, parse_bins
from detector.errors import InputError


def _gt(image_id, boxes, labels, crowd=None, size=(100, 100)):
    return {"image_id": image_id, "boxes": np.asarray(boxes, dtype=float).reshape(-1, 4),
            "labels": np.asarray(labels), "height": size[0], "width": size[1],
            "iscrowd": np.asarray(crowd if crowd is not None else [0] * len(labels))}


def _dt(boxes, labels, scores):
    return {"boxes": np.asarray(boxes, dtype=float).reshape(-1, 4), "labels": np.asarray(labels),
            "scores": np.asarray(scores, dtype=float)}


NONE = _dt(np.zeros((0, 4)), [], [])


def _pycocotools_stats(gts, dets, tmp_path):
    """The reference path: COCO json files, loadRes, evaluate, accumulate, summarize."""
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    images = [{"id": g["image_id"], "width": g["width"], "height": g["height"]} for g in gts]
    anns, res = [], []
    for g, d in zip(gts, dets):
        for b, lab, c in zip(g["boxes"], g["labels"], g["iscrowd"]):
            anns.append({"id": len(anns) + 1, "image_id": g["image_id"], "category_id": int(lab),
                         "bbox": [b[0], b[1], b[2] - b[0], b[3] - b[1]],
                         "area": (b[2] - b[0]) * (b[3] - b[1]), "iscrowd": int(c)})
        for b, lab, s in zip(d["boxes"], d["labels"], d["scores"]):
            res.append({"image_id": g["image_id"], "category_id": int(lab),
                        "bbox": [b[0], b[1], b[2] - b[0], b[3] - b[1]], "score": float(s)})
    gt_file = tmp_path / "gt.json"
    gt_file.write_text(json.dumps({"images": images, "annotations": anns, "categories": [
        {"id": 1, "name": "car"}, {"id": 2, "name": "person"}, {"id": 3, "name": "bicycle"}]}))
    res_file = tmp_path / "res.json"
    res_file.write_text(json.dumps(res))
    with contextlib.redirect_stdout(io.StringIO()):
        coco = COCO(str(gt_file))
        ev = COCOeval(coco, coco.loadRes(str(res_file)), "bbox")
        ev.evaluate()
        ev.accumulate()
        ev.summarize()
    return ev.stats


def test_perfect_predictions_score_one_and_none_score_zero():
    gts = [_gt(1, [[10, 10, 50, 60], [60, 20, 90, 40]], [1, 2]), _gt(2, [[5, 5, 30, 90]], [3])]
    perfect = [_dt(g["boxes"], g["labels"], [0.9] * len(g["labels"])) for g in gts]
    m = evaluate_detections(gts, perfect)
    for k in ("map", "map_50", "map_75"):
        assert m["overall"][k] == pytest.approx(1.0, abs=1e-9)
    assert all(c["map"] == pytest.approx(1.0, abs=1e-9) for c in m["per_class"].values())
    m0 = evaluate_detections(gts, [NONE, NONE])
    assert m0["overall"]["map"] == m0["overall"]["map_50"] == m0["overall"]["map_75"] == 0.0


def test_partly_overlapping_box_counts_only_at_low_iou_thresholds():
    # ground truth 40 x 40; the detection is shifted by 10 px: IoU = 1200 / 2000 = 0.6
    gts = [_gt(1, [[0, 0, 40, 40]], [1])]
    m = evaluate_detections(gts, [_dt([[10, 0, 50, 40]], [1], [0.8])])
    o = m["overall"]
    assert o["map_50"] == pytest.approx(1.0) and o["map_75"] == 0.0
    assert o["map"] == pytest.approx(0.3)  # matched at IoU .50, .55 and .60 of ten thresholds
    # half overlap (shift by half the width): IoU 1/3, a miss at every threshold
    m = evaluate_detections(gts, [_dt([[20, 0, 60, 40]], [1], [0.8])])
    assert m["overall"]["map_50"] == 0.0


def test_agrees_with_pycocotools_on_a_mixed_case(tmp_path):
    rng = np.random.default_rng(0)
    gts, dets = [], []
    for i in range(6):
        n = int(rng.integers(0, 4))
        xy = rng.uniform(0, 60, (n, 2))
        wh = rng.uniform(8, 40, (n, 2))
        boxes = np.concatenate([xy, xy + wh], 1)
        labels = rng.integers(1, 4, n)
        crowd = (rng.random(n) < 0.2).astype(int)
        gts.append(_gt(i + 1, boxes, labels, crowd))
        jitter = boxes + rng.normal(0, 3, boxes.shape)
        extra = np.concatenate([rng.uniform(0, 50, (2, 2)), rng.uniform(55, 99, (2, 2))], 1)
        dets.append(_dt(np.concatenate([jitter, extra]),
                        np.concatenate([labels, rng.integers(1, 4, 2)]), rng.random(n + 2)))
    m = evaluate_detections(gts, dets)
    ref = _pycocotools_stats(gts, dets, tmp_path)
    assert m["overall"]["map"] == pytest.approx(ref[0], abs=1e-12)
    assert m["overall"]["map_50"] == pytest.approx(ref[1], abs=1e-12)
    assert m["overall"]["map_75"] == pytest.approx(ref[2], abs=1e-12)


def test_difficult_boxes_are_ignored():
    gts = [_gt(1, [[0, 0, 40, 40], [50, 50, 90, 90]], [1, 1], crowd=[0, 1])]
    found_easy = evaluate_detections(gts, [_dt([[0, 0, 40, 40]], [1], [0.9])])
    both = evaluate_detections(gts, [_dt([[0, 0, 40, 40], [50, 50, 90, 90]], [1, 1], [0.9, 0.8])])
    assert found_easy["overall"]["map"] == pytest.approx(1.0, abs=1e-9)
    assert both["overall"]["map"] == pytest.approx(1.0, abs=1e-9)
    assert found_easy["overall"]["objects"] == 1


def test_difficult_boxes_follow_voc_hand_worked_case():
    """One real car A and one difficult car B. Worked by hand (AP over 101 recall points):

    - d_B (0.9) on B, d_A (0.7) on A: d_B is neither TP nor FP, d_A is TP -> AP 1.0
      (if B were absent from the ground truth, d_B would be an FP first: AP 0.5);
    - d_B (0.9), d_B' (0.8) both on B, d_A (0.7): B matches once, so d_B' is an FP ranked
      before the TP -> precision 1/2 at recall 1, AP 0.5. COCO crowd semantics would let B
      absorb both (AP 1.0); ignoring B entirely would count both as FPs (AP 1/3).
    """
    a, b = [0, 0, 40, 40], [50, 50, 90, 90]
    gts = [_gt(1, [a, b], [1, 1], crowd=[0, 1])]
    one = evaluate_detections(gts, [_dt([b, a], [1, 1], [0.9, 0.7])])
    assert one["overall"]["map_50"] == pytest.approx(1.0, abs=1e-9)
    without_b = evaluate_detections([_gt(1, [a], [1])], [_dt([b, a], [1, 1], [0.9, 0.7])])
    assert without_b["overall"]["map_50"] == pytest.approx(0.5, abs=1e-9)
    dup = evaluate_detections(gts, [_dt([b, b, a], [1, 1, 1], [0.9, 0.8, 0.7])])
    assert dup["overall"]["map_50"] == pytest.approx(0.5, abs=1e-9)
    absent = evaluate_detections([_gt(1, [a], [1])], [_dt([b, b, a], [1, 1, 1], [0.9, 0.8, 0.7])])
    assert absent["overall"]["map_50"] == pytest.approx(1 / 3, abs=1e-9)
    # plain IoU, not COCO's crowd IoU (intersection over the detection's area): a small
    # detection inside B overlaps it by IoU 0.25 < 0.5, so it is an FP ranked first
    inside = evaluate_detections(gts, [_dt([[50, 50, 70, 70], a], [1, 1], [0.9, 0.7])])
    assert inside["overall"]["map_50"] == pytest.approx(0.5, abs=1e-9)


def test_empty_ground_truth_and_empty_predictions_do_not_crash():
    empty = [_gt(1, np.zeros((0, 4)), []), _gt(2, np.zeros((0, 4)), [])]
    m = evaluate_detections(empty, [_dt([[0, 0, 10, 10]], [1], [0.5]), NONE])
    assert m["overall"]["map"] is None and m["overall"]["objects"] == 0
    m = evaluate_detections(empty, [NONE, NONE], cameras=np.array([[100, 0.01, 4, 35]] * 2))
    assert m["overall"]["map_50"] is None
    assert evaluate_detections([], [])["overall"]["images"] == 0


def test_camera_parameter_bins_split_the_images():
    gts = [_gt(1, [[0, 0, 40, 40]], [1]), _gt(2, [[0, 0, 40, 40]], [2]),
           _gt(3, [[0, 0, 40, 40]], [3])]
    dets = [_dt([[0, 0, 40, 40]], [1], [0.9]), NONE, _dt([[0, 0, 40, 40]], [3], [0.9])]
    cams = np.array([[100, 1 / 1000, 2.8, 18], [800, 1 / 60, 5.6, 35], [3200, 1 / 15, 11, 55]])
    m = evaluate_detections(gts, dets, cameras=cams)
    iso = {r["label"]: r for r in m["per_bin"]["iso"]}
    assert list(iso) == ["<400", "400-1600", "1600+"]
    assert [iso[k]["images"] for k in iso] == [1, 1, 1]
    assert iso["<400"]["map_50"] == pytest.approx(1.0) and iso["400-1600"]["map_50"] == 0.0
    assert iso["1600+"]["per_class"]["bicycle"]["map"] == pytest.approx(1.0)
    exp = {r["label"]: r for r in m["per_bin"]["exposure_time_s"]}
    assert exp["<1/500 s"]["images"] == 1 and exp["1/500-1/125 s"]["images"] == 0
    assert exp["1/500-1/125 s"]["map"] is None
    assert sum(r["images"] for r in m["per_bin"]["focal_length_mm"]) == 3
    assert m["overall"]["map_50"] == pytest.approx(2 / 3)


def test_bins_parse_and_validate():
    assert parse_bins(["f_number=2,4,8"])["f_number"] == (2.0, 4.0, 8.0)
    assert [b[0] for b in bin_labels("focal_length_mm", (24, 50))] == ["<24 mm", "24-50 mm",
                                                                        "50 mm+"]
    with pytest.raises(InputError, match="unknown camera setting"):
        parse_bins(["shutter=1,2"])
    with pytest.raises(InputError, match="increasing"):
        parse_bins(["iso=1600,400"])


def test_evaluate_command_writes_metrics_and_plot(tmp_path, capsys):
    import torch
    from fixtures_canonical import make_canonical_dataset

    from detector.checkpoint import save_checkpoint
    from detector.cli import main
    from detector.data.camera import CameraStats
    from detector.model import build_model

    root = make_canonical_dataset(tmp_path / "ds", n=4, size=(64, 64), seed=2)
    torch.manual_seed(0)
    model = build_model("raw-cam", backbone="resnet18", box_head_width=64,
                        camera_stats=CameraStats.identity())
    ckpt = save_checkpoint(tmp_path / "run" / "m.pt", model)
    assert main(["evaluate", "--checkpoint", str(ckpt), "--data", str(root), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "mAP@.5" in text and "iso:" in text and "person" in text
    out = tmp_path / "run" / "eval-ds"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["model"] == "raw-cam" and metrics["overall"]["images"] == 4
    assert set(metrics["per_bin"]) == {"iso", "exposure_time_s", "f_number", "focal_length_mm"}
    png = (out / "precision_recall.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["evaluate", "--checkpoint", str(ckpt), "--data", f"{root}#test", "--json",
                 "--out", str(tmp_path / "e2"), "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["overall"]["images"] == 1
