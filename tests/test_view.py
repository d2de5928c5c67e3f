"""``detector view``: the page's data (matching, filters, AP), its files, and the page itself
in a real headless browser (Debian's chromium + chromium-driver, driven by Selenium)."""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from fixtures_canonical import make_canonical_dataset
from PIL import Image

from detector.cli import main
from detector.engine.evaluate import evaluate_detections, match_detections
from rawsight_format.folder import read_item_meta
from rawsight_format.manifest import read_manifest
from rawsight_format.voc import read_voc

CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--window-size=1400,1000")


def page_data(index: Path) -> dict:
    """The JSON the page's script reads, parsed back out of index.html."""
    text = index.read_text(encoding="utf-8")
    m = re.search(r'<script id="data" type="application/json">(.*?)</script>', text, re.DOTALL)
    assert m, "index.html holds no data script"
    return json.loads(m.group(1))


def write_predict_output(root: Path, out: Path, *, seed: int = 0, score_thresh: float = 0.3,
                         ) -> dict[str, list[dict]]:
    """A ``detector predict`` output folder for dataset ``root`` written by hand (the keys
    predict_inputs writes): item k keeps every non-difficult box as a detection (score 0.9,
    shifted by one pixel) except that odd items lose their first such box (missed), and
    items divisible by 3 get one false positive (score 0.4, a class-1 box in a corner).
    Returns the detections per item id."""
    rng = np.random.default_rng(seed)
    out.mkdir(parents=True, exist_ok=True)
    written, dets_by_id = [], {}
    for k, item_id in enumerate(read_manifest(root)["ids"]):
        meta, _, _ = read_item_meta(root, item_id)
        ann = read_voc(root / "annotations" / f"{item_id}.xml")
        real = [o for o in ann.objects if not o.difficult]
        if k % 2 and real:
            real = real[1:]
        dets = [{"label": o.name, "category_id": {"car": 1, "person": 2, "bicycle": 3}[o.name],
                 "score": round(0.9 - 0.01 * j, 4),
                 "box": [o.box[0] + 1, o.box[1], o.box[2] + 1, o.box[3]]}
                for j, o in enumerate(real)]
        if k % 3 == 0:
            dets.append({"label": "car", "category_id": 1, "score": 0.4,
                         "box": [0.0, 0.0, 4.0 + float(rng.integers(0, 2)), 4.0]})
        record = {"source": f"{root}:{item_id}", "checkpoint": "hand-written", "model": "raw-cam",
                  "representation": "mosaic", "image_size": [meta["height"], meta["width"]],
                  "camera": meta["camera"], "score_thresh": score_thresh,
                  "info": {"dataset": str(root), "id": item_id}, "detections": dets,
                  "ground_truth": []}
        (out / f"{item_id}.json").write_text(json.dumps(record))
        written.append({"source": record["source"], "png": str(out / f"{item_id}.png"),
                        "json": str(out / f"{item_id}.json"), "detections": len(dets)})
        dets_by_id[item_id] = dets
    (out / "predictions.json").write_text(json.dumps({"written": written, "failed": {}}))
    return dets_by_id


@pytest.fixture(scope="module")
def viewed(tmp_path_factory):
    """A small dataset (half with rgb/ renditions), hand-written predictions, the page."""
    base = tmp_path_factory.mktemp("view")
    root = make_canonical_dataset(base / "ds", n=8, size=(40, 60), seed=3)
    for item_id in ("000001", "000006"):  # these show a rendering of the raw mosaic
        meta_path = root / "meta" / f"{item_id}.json"
        meta = json.loads(meta_path.read_text())
        (root / meta.pop("rgb_file")).unlink()
        meta["rgb_file"] = None
        meta_path.write_text(json.dumps(meta))
    dets = write_predict_output(root, base / "pred")
    out = base / "page"
    assert main(["view", str(root), "--predictions", str(base / "pred"), "--out", str(out),
                 "--quiet"]) == 0
    return {"root": root, "out": out, "dets": dets, "data": page_data(out / "index.html")}


def test_match_detections_is_pycocotools_matching_at_iou_half():
    gt = [{"image_id": 1, "boxes": [[0, 0, 10, 10], [20, 0, 30, 10], [40, 0, 50, 10],
                                    [60, 0, 70, 10]],
           "labels": [1, 1, 2, 1], "iscrowd": [0, 0, 0, 1]}]
    dt = [{"boxes": [[0, 0, 10, 10],     # tp on box 0
                     [0, 0, 10, 10],     # duplicate: fp
                     [20, 0, 26, 10],    # IoU 0.6 with box 1: tp
                     [40, 0, 50, 10],    # right place, wrong class: fp (box 2 missed)
                     [60, 0, 70, 10]],   # on the difficult box: counts neither way
           "labels": [1, 1, 1, 1, 1], "scores": [0.9, 0.8, 0.7, 0.6, 0.5]}]
    m = match_detections(gt, dt)[0]
    assert [d["status"] for d in m["detections"]] == ["tp", "fp", "tp", "fp", "difficult"]
    assert [d["match"] for d in m["detections"]] == [0, None, 1, None, 3]
    assert [g["status"] for g in m["ground_truth"]] == ["matched", "matched", "missed",
                                                        "difficult"]
    # at IoU 0.65 the 0.6-overlap detection no longer counts
    m65 = match_detections(gt, dt, iou_threshold=0.65)[0]
    assert m65["detections"][2]["status"] == "fp" and m65["ground_truth"][1]["status"] == "missed"


def test_page_data_statuses_counts_and_filters(viewed):
    data = viewed["data"]
    assert len(data["items"]) == 8 and data["problems"] == []
    for k, item in enumerate(data["items"]):
        real = [g for g in item["ground_truth"] if not g["difficult"]]
        assert all(g["status"] == "difficult" for g in item["ground_truth"] if g["difficult"])
        missed = 1 if (k % 2 and real) else 0
        fp = 1 if k % 3 == 0 else 0
        assert item["counts"] == {"tp": len(real) - missed, "fp": fp, "missed": missed}, k
        assert item["has_errors"] == bool(fp or missed)
        assert sorted(d["status"] for d in item["detections"]) == sorted(
            ["tp"] * (len(real) - missed) + ["fp"] * fp)
        assert item["splits"] == (["train"] if k < 6 else ["test"])
        assert item["rendering"] == ("mosaic" if item["id"] in ("000001", "000006") else "rgb")
        full = Image.open(viewed["out"] / item["image"])
        assert full.size == (60, 40)  # the mosaic's own size: boxes line up with it
    assert data["filters"]["split"] == ["test", "train"]
    iso_bins = {item["bins"]["iso"] for item in data["items"]}
    assert set(data["filters"]["iso"]) == iso_bins and len(iso_bins) >= 2
    # the AP table is pycocotools' on the same boxes
    rows = {r["name"]: r for r in data["metrics"]["rows"]}
    assert "score >= 0.3" in data["metrics"]["note"]
    assert (viewed["out"] / "precision_recall.png").is_file()
    assert 0.0 < rows["all"]["map_50"] < 1.0  # missed boxes lower the recall


def test_page_ap_equals_evaluate_detections_on_the_same_data(viewed):
    from detector.view.collect import (
        attach_predictions,
        coco_inputs,
        read_dataset,
        read_predictions,
    )

    items, _ = read_dataset(viewed["root"])
    attach_predictions(items, read_predictions(viewed["out"].parent / "pred"), viewed["root"])
    gts, dets, _ = coco_inputs(items)
    want = evaluate_detections(gts, dets)
    rows = {r["name"]: r for r in viewed["data"]["metrics"]["rows"]}
    assert rows["all"]["map_50"] == pytest.approx(want["overall"]["map_50"])
    for name, c in want["per_class"].items():
        assert rows[name]["map"] == (pytest.approx(c["map"]) if c["map"] is not None else None)


def test_view_of_a_run_as_make_demo_does_on_a_prepared_dataset(tmp_path, capsys):
    """``detector evaluate`` and ``detector predict`` of a tiny random model into a run folder,
    then ``detector view DATASET --predictions RUN`` (the demo's last steps), on a
    PASCAL-RAW-like prepared dataset (float .npy raw, no rgb/, no lighting): every record
    finds its item, every box a status, and the AP table and curve are evaluate's."""
    import torch

    from detector.checkpoint import save_checkpoint
    from detector.data.camera import CameraStats
    from detector.model import build_model

    root = make_canonical_dataset(tmp_path / "prep", n=4, size=(40, 60), source="pascalraw",
                                  raw_format="npy", with_rgb=False)
    torch.manual_seed(0)
    model = build_model("raw-cam", representation="mosaic", camera_stats=CameraStats.identity(),
                        backbone="resnet18", box_head_width=64, box_score_thresh=0.0)
    run = tmp_path / "run"
    ckpt = save_checkpoint(run / "best.pt", model)
    assert main(["evaluate", "--checkpoint", str(ckpt), "--data", f"{root}#test", "--out",
                 str(run / "eval"), "--quiet"]) == 0
    assert main(["predict", "--checkpoint", str(ckpt), f"{root}#test", "--out",
                 str(run / "predictions"), "--score-thresh", "0", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["view", str(root), "--predictions", str(run), "--out", str(run / "view"),
                 "--quiet"]) == 0
    assert f"-> {run / 'view' / 'index.html'}" in capsys.readouterr().out
    data = page_data(run / "view" / "index.html")
    with_pred = [it for it in data["items"] if it["detections"] is not None]
    assert [it["id"] for it in with_pred] == ["000003"]  # the test split
    assert with_pred[0]["detections"], "a score threshold of 0 keeps detections"
    assert all(d["status"] in ("tp", "fp", "difficult") for d in with_pred[0]["detections"])
    assert all(it["rendering"] == "mosaic" and it["lighting"] == "not recorded"
               for it in data["items"])
    assert all(it["camera"]["iso"] is not None for it in data["items"])
    metrics = json.loads((run / "eval" / "metrics.json").read_text())
    rows = {r["name"]: r for r in data["metrics"]["rows"]}
    assert "from detector evaluate" in data["metrics"]["note"]
    assert rows["all"]["map_50"] == metrics["overall"]["map_50"]
    assert all(rows[k]["map"] == c["map"] for k, c in metrics["per_class"].items())
    assert ((run / "view" / "precision_recall.png").read_bytes()
            == (run / "eval" / "precision_recall.png").read_bytes())


def test_bad_inputs_are_one_sentence_and_the_rest_is_shown(tmp_path, capsys):
    root = make_canonical_dataset(tmp_path / "ds", n=4, size=(40, 60))
    pred = tmp_path / "pred"
    write_predict_output(root, pred)
    (pred / "000002.json").write_text("{not json")
    record = json.loads((pred / "000003.json").read_text())
    record["image_size"] = [20, 30]  # predicted on another size: its boxes would not line up
    (pred / "000003.json").write_text(json.dumps(record))
    (root / "annotations" / "000001.xml").write_text("<annotation>")
    rc = main(["view", str(root), "--predictions", str(pred), "--out", str(tmp_path / "p"),
               "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert f"{pred / '000002.json'}: the predict record is not valid JSON" in err
    assert f"{root / 'annotations' / '000001.xml'}: the XML does not parse" in err
    assert "Traceback" not in err
    data = page_data(tmp_path / "p" / "index.html")
    assert [it["id"] for it in data["items"]] == ["000000", "000002", "000003"]
    assert data["items"][2]["detections"] is None
    assert any("000003.json: image_size [20, 30] differs from 000003's 40 x 60 mosaic" in p
               for p in data["problems"])
    assert len(data["problems"]) == 4  # 3 files, and 000001's record without its item
    assert any("000001.json: item 000001 is not among the items shown" in p
               for p in data["problems"])
    # a record of a raw file (no dataset item) and a folder that is no dataset
    raw_record = tmp_path / "raw.json"
    raw_record.write_text(json.dumps({"source": "frame.dng", "detections": [], "info": {}}))
    assert main(["view", str(root), "--predictions", str(raw_record), "--out",
                 str(tmp_path / "q"), "--quiet"]) == 2
    assert "names no dataset item" in capsys.readouterr().err
    # records of another dataset that has the same ids
    other = make_canonical_dataset(tmp_path / "other", n=4, size=(40, 60), seed=5)
    write_predict_output(other, tmp_path / "other-pred")
    assert main(["view", str(root), "--predictions", str(tmp_path / "other-pred"), "--out",
                 str(tmp_path / "o"), "--quiet"]) == 2
    assert f"predicted on {other}, not on {root}" in capsys.readouterr().err
    assert all(it["detections"] is None
               for it in page_data(tmp_path / "o" / "index.html")["items"])
    assert main(["view", str(tmp_path), "--out", str(tmp_path / "r"), "--quiet"]) == 2
    assert "no such dataset manifest" in capsys.readouterr().err


def test_page_cannot_be_broken_by_strings_in_meta(tmp_path):
    root = make_canonical_dataset(tmp_path / "ds", n=2, size=(40, 60))
    meta_path = root / "meta" / "000000.json"
    meta = json.loads(meta_path.read_text())
    meta["note"] = "</script><script>alert(1)</script>"
    meta_path.write_text(json.dumps(meta))
    assert main(["view", str(root), "--out", str(tmp_path / "p"), "--quiet"]) == 0
    html = (tmp_path / "p" / "index.html").read_text()
    assert "alert(1)</script>" not in html
    assert page_data(tmp_path / "p" / "index.html")["items"][0]["meta"]["note"] == meta["note"]


def test_same_inputs_same_bytes(viewed, tmp_path):
    out = tmp_path / "again"
    assert main(["view", str(viewed["root"]), "--predictions", str(viewed["out"].parent / "pred"),
                 "--out", str(out), "--quiet"]) == 0
    assert (out / "index.html").read_bytes() == (viewed["out"] / "index.html").read_bytes()
    for sub in ("images", "thumbs"):
        for f in sorted((viewed["out"] / sub).iterdir()):
            assert (out / sub / f.name).read_bytes() == f.read_bytes(), f


# -- the page in a real browser ---------------------------------------------------------------

def start_chromium(user_data_dir: Path):
    """Headless Debian chromium through chromium-driver; fails under CI=true when absent."""
    def missing(msg: str):
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(msg)
        pytest.skip(msg)

    if not (CHROMIUM and CHROMEDRIVER):
        missing("detector view's browser test needs Debian's chromium and chromium-driver "
                "(make setup installs them: apt-get install chromium chromium-driver)")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing("detector view's browser test needs selenium (pip install -e '.[dev]')")

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in CHROMIUM_FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={user_data_dir}")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


def visible_cards(driver) -> int:
    return len([c for c in driver.find_elements("css selector", ".card") if c.is_displayed()])


@pytest.mark.timeout(180)
def test_page_in_headless_chromium(viewed, tmp_path):
    from selenium.webdriver.support.ui import Select, WebDriverWait

    driver = start_chromium(tmp_path / "chromium-profile")
    try:
        driver.get((viewed["out"] / "index.html").as_uri())
        WebDriverWait(driver, 20).until(
            lambda d: d.execute_script("return document.readyState") == "complete")
        items = viewed["data"]["items"]
        assert visible_cards(driver) == len(items)
        assert driver.find_element("id", "count").text == f"{len(items)} of {len(items)} images"
        # a filter changes the number of visible images
        Select(driver.find_element("id", "f-split")).select_by_value("test")
        n_test = sum("test" in it["splits"] for it in items)
        assert 0 < n_test < len(items) and visible_cards(driver) == n_test
        Select(driver.find_element("id", "f-split")).select_by_value("")
        driver.find_element("id", "f-errors").click()
        assert visible_cards(driver) == sum(it["has_errors"] for it in items) < len(items)
        driver.find_element("id", "f-errors").click()
        # the boxes are drawn: one rect per box in the first card
        first = driver.find_elements("css selector", ".card")[0]
        n_boxes = len(items[0]["ground_truth"]) + len(items[0]["detections"])
        assert len(first.find_elements("css selector", "svg > rect")) == n_boxes
        assert first.find_elements("css selector", "rect.det-fp")  # item 0 has its fp
        # a click opens the detail view: the full-size picture, its boxes, its camera
        assert not driver.find_element("id", "detail").is_displayed()
        first.click()
        WebDriverWait(driver, 10).until(lambda d: d.find_element("id", "detail").is_displayed())
        WebDriverWait(driver, 10).until(lambda d: d.execute_script(
            "const i = document.getElementById('detail-image'); return i.complete && "
            "i.naturalWidth"))
        assert driver.execute_script(
            "return document.getElementById('detail-image').naturalWidth") == items[0]["width"]
        side = driver.find_element("id", "detail-side").text
        assert "false positive" not in side and "fp" in side and "exposure_time_s" in side
        assert driver.execute_script("return document.getElementById('pr-curve').naturalWidth")
        severe = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert severe == [], severe
    finally:
        driver.quit()
