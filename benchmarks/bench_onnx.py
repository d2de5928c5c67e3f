"""onnxruntime CPU latency from a full-size raw file to detections: raw path vs RGB path.

Both detectors are exported with ``detector export``'s code (:mod:`detector.engine.export`)
and run in onnxruntime on the CPU, batch 1, interleaved A B A B in one run:

    raw path = decode + Bayer-preserving 10x down-sampling (detector.data.rawio) + detect
               (raw-cam model on the 400 x 600 mosaic, camera settings from the file);
    RGB path = decode + rawpy's full ISP (``postprocess``: demosaic, white balance, colour,
               gamma) + resize to 600 x 400 + detect (rgb model, same backbone).

The file is a synthetic PASCAL-RAW-sized DNG (4012 x 6034 RGGB, 12 bit) unless --raw names
one. Random weights (seeded); the score threshold is 0 so both models keep 100 detections
and do the same post-processing work.

Usage: ``python benchmarks/bench_onnx.py [--backbone resnet18] [--repeats N] [--threads N]
[--raw FILE]``. Prints figures and the ratio; asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


def _export(kind: str, backbone: str, folder: Path, threads: int):
    import torch

    from detector.data.camera import CameraStats
    from detector.engine.export import export_onnx, onnx_session
    from detector.model import build_model

    torch.manual_seed(0)
    stats = CameraStats.fit([[100.0, 1 / 500, 4.0, 35.0], [3200.0, 1 / 15, 2.8, 55.0]]) \
        if kind == "raw-cam" else None
    model = build_model(kind, backbone=backbone, camera_stats=stats, box_score_thresh=0.0)
    t0 = time.perf_counter()
    info = export_onnx(model, folder / f"{kind}.onnx", height=400, width=600)
    seconds = time.perf_counter() - t0
    return onnx_session(info["path"], threads=threads), seconds


def bench(path: Path, backbone: str, repeats: int, threads: int, folder: Path) -> dict:
    import numpy as np
    import rawpy
    from PIL import Image

    from detector.data.camera import camera_vector
    from detector.data.rawio import downsample_raw_file
    from detector.engine.export import run_onnx
    from detector.engine.predict import fit_crop
    from rawsight_format.rawmeta import read_raw_metadata

    raw_sess, raw_export_s = _export("raw-cam", backbone, folder, threads)
    rgb_sess, rgb_export_s = _export("rgb", backbone, folder, threads)
    meta = read_raw_metadata(path)
    crop = fit_crop((int(meta.height), int(meta.width)), 10, (6, 6, 16, 18))
    times = {"raw": {"decode+downsample": [], "detect": []},
             "rgb": {"decode+isp": [], "resize": [], "detect": []}}

    def raw_path():
        t0 = time.perf_counter()
        img = downsample_raw_file(path, factor=10, crop=crop)
        x = np.clip(img.mosaic / np.float32(img.white_level), 0, 1)[None].astype(np.float32)
        cam = camera_vector(img.camera, where=str(path))[None].astype(np.float32)
        t1 = time.perf_counter()
        n = len(run_onnx(raw_sess, x, cam)["scores"])
        t2 = time.perf_counter()
        return (t1 - t0, t2 - t1), x.shape[-2:], n

    def rgb_path(size):
        t0 = time.perf_counter()
        with rawpy.imread(str(path)) as raw:
            rgb = raw.postprocess()  # LibRaw's full ISP, default settings (AHD demosaic)
        t1 = time.perf_counter()
        small = np.array(Image.fromarray(rgb).resize((size[1], size[0]), Image.BILINEAR))
        x = np.ascontiguousarray(small.transpose(2, 0, 1), dtype=np.float32) / 255.0
        t2 = time.perf_counter()
        n = len(run_onnx(rgb_sess, x)["scores"])
        t3 = time.perf_counter()
        return (t1 - t0, t2 - t1, t3 - t2), n

    _, size, _ = raw_path()  # warm-up both
    rgb_path(size)
    for _ in range(repeats):
        stages, size, n_raw = raw_path()
        for k, v in zip(times["raw"], stages):
            times["raw"][k].append(v)
        stages, n_rgb = rgb_path(size)
        for k, v in zip(times["rgb"], stages):
            times["rgb"][k].append(v)
    return {"times": times, "size": tuple(size), "detections": (n_raw, n_rgb),
            "source_shape": (int(meta.height), int(meta.width)),
            "export_s": (raw_export_s, rgb_export_s)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--backbone", default="resnet18",
                    choices=("resnet50", "resnet18", "mobilenet_v3"))
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    ap.add_argument("--threads", type=int, default=1, help="onnxruntime intra-op threads")
    ap.add_argument("--raw", default=None, help="full-size raw file (default: a synthetic "
                                                "4012 x 6034 DNG)")
    args = ap.parse_args(argv)
    try:
        import onnxruntime
    except ImportError:
        print("onnxruntime is not installed (pip install 'rawsight[onnx]'); nothing to measure")
        return 0
    load = os.getloadavg()
    print(f"onnxruntime {onnxruntime.__version__} CPU, {args.threads} thread(s), backbone "
          f"{args.backbone}, {args.repeats} repeats; load average {load[0]:.2f} on "
          f"{os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        from bench_model import bench_raw_file

        path = bench_raw_file(args.raw, Path(tmp))
        r = bench(path, args.backbone, max(1, args.repeats), args.threads, Path(tmp))
    med = statistics.median
    t = r["times"]
    raw_total = sum(med(v) for v in t["raw"].values())
    rgb_total = sum(med(v) for v in t["rgb"].values())
    print(f"file {path.name}: {r['source_shape'][0]} x {r['source_shape'][1]} photosites -> "
          f"{r['size'][0]} x {r['size'][1]}; export {r['export_s'][0]:.1f} s (raw-cam), "
          f"{r['export_s'][1]:.1f} s (rgb); detections {r['detections'][0]} / "
          f"{r['detections'][1]}")
    print("raw path (onnxruntime): " + ", ".join(f"{k} {med(v):.3f} s" for k, v in t["raw"].items())
          + f"  = {raw_total:.3f} s")
    print("RGB path (onnxruntime): " + ", ".join(f"{k} {med(v):.3f} s" for k, v in t["rgb"].items())
          + f"  = {rgb_total:.3f} s")
    pre_rgb = med(t["rgb"]["decode+isp"]) + med(t["rgb"]["resize"])
    print(f"RGB / raw latency ratio {rgb_total / raw_total:.2f} (detect alone "
          f"{med(t['rgb']['detect']) / med(t['raw']['detect']):.2f}; pre-processing "
          f"{pre_rgb / med(t['raw']['decode+downsample']):.1f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
