"""Speed and memory of the detectors, measured side by side in one run.

1. Training step and inference time at 400 x 600, batch 4, for ``raw`` and ``raw-cam``
   (same weights for the shared part, lr 0 so they stay equal and do the same detection
   work), interleaved A B A B so that load from other processes hits both alike; the
   camera branch's overhead (target: under 3 %), and the branch timed on its own.
2. Latency from a full-size raw file to detections, batch 1:
   raw path  = decode + Bayer-preserving 10x down-sampling (detector.data.rawio) + detect
               (raw model, 400 x 600 mosaic);
   RGB path  = decode + rawpy's full ISP (``postprocess``: demosaic, white balance, colour,
               gamma) + resize to 600 x 400 + detect (rgb model).
   The file is a synthetic PASCAL-RAW-sized DNG (4012 x 6034 RGGB, 12 bit) unless --raw
   names one.
4. Step cost (``--only step-cost``): a full training step of the ``cpu-small`` model (ResNet-18
   raw, packed 4 x 100 x 150 frames, batch 4, 64 RoIs, 256-wide head) against the forward +
   backward of its backbone + FPN alone on the same batch, interleaved, for FPN widths 256
   (torchvision's) and 128 (cpu-small's), with torch.profiler's top operators of one step.
   Target: a full step <= 2x backbone + FPN.
5. Mixed precision (``--only amp``): training step and inference of the ``cpu-small`` raw-cam
   model (packed 4 x 100 x 150, batch 4) in float32, under ``--amp`` (autocast bfloat16 on
   the CPU, float16 + GradScaler on CUDA) and under ``--amp`` with channels_last,
   interleaved; the speed ratios amp / float32.
3. Peak memory of training (peak RSS of a child process running the training steps on the
   CPU; ``torch.cuda.max_memory_allocated`` on CUDA).

Usage: ``python benchmarks/bench_model.py [--backbone resnet50|resnet18|mobilenet_v3]
[--repeats N] [--device auto|cpu|cuda] [--raw FILE]``. Prints figures and ratios; asserts
nothing (speed targets live here, not in tests).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

H, W, BATCH = 400, 600, 4
CAMERAS = [[100.0, 1 / 500, 4.0, 35.0], [400.0, 1 / 60, 5.6, 50.0],
           [1600.0, 1 / 30, 8.0, 18.0], [3200.0, 1 / 15, 2.8, 55.0]]


def _sync(device) -> None:
    import torch

    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _build(kind: str, backbone: str, device, seed: int = 0, **kw):
    import torch

    from detector.data.camera import CameraStats
    from detector.model import build_model

    torch.manual_seed(seed)
    stats = CameraStats.fit(CAMERAS) if kind == "raw-cam" else None
    return build_model(kind, backbone=backbone, camera_stats=stats, **kw).to(device)


def _batch(device, channels: int = 1):
    import torch

    g = torch.Generator().manual_seed(0)
    images = [torch.rand(channels, H, W, generator=g).to(device) for _ in range(BATCH)]
    targets = []
    for k in range(BATCH):
        boxes = torch.tensor([[50.0 + 20 * k, 60.0, 200.0 + 20 * k, 180.0],
                              [300.0, 100.0 + 10 * k, 340.0, 220.0 + 10 * k]], device=device)
        targets.append({"boxes": boxes, "labels": torch.tensor([1, 2], device=device)})
    cameras = torch.tensor(CAMERAS, device=device)
    return images, targets, cameras


def _train_step(model, opt, images, targets, cameras) -> None:
    losses = model.compute_losses(images, cameras, targets)
    loss = sum(losses.values())
    opt.zero_grad(set_to_none=True)
    loss.backward()
    opt.step()


def bench_branch_overhead(backbone: str, repeats: int, device) -> dict:
    import torch

    # Same seed: raw-cam starts equal to raw (gate at identity), and lr 0 keeps it so, so
    # both do exactly the same RPN / RoI / NMS work and the difference is the camera branch
    # (its full computation runs; an identity gate costs as much as any other).
    models = {k: _build(k, backbone, device) for k in ("raw", "raw-cam")}
    opts = {k: torch.optim.SGD([p for p in m.parameters() if p.requires_grad], lr=0.0,
                               momentum=0.9) for k, m in models.items()}
    images, targets, cameras = _batch(device)
    times: dict[str, dict[str, list[float]]] = {k: {"train": [], "infer": []} for k in models}
    for k, m in models.items():  # warm-up (allocator, kernels)
        m.train()
        _train_step(m, opts[k], images, targets, cameras)
        m.detect(images, cameras)
    for _ in range(repeats):
        for k, m in models.items():
            m.train()
            _sync(device)
            t0 = time.perf_counter()
            _train_step(m, opts[k], images, targets, cameras)
            _sync(device)
            times[k]["train"].append(time.perf_counter() - t0)
            _sync(device)
            t0 = time.perf_counter()
            m.detect(images, cameras)
            _sync(device)
            times[k]["infer"].append(time.perf_counter() - t0)
    enc = models["raw-cam"].frcnn.backbone.encoder
    n_enc = sum(p.numel() for p in enc.parameters())
    n_all = sum(p.numel() for p in models["raw-cam"].parameters())
    return {"times": times, "encoder_params": n_enc, "model_params": n_all}


def bench_encoder_alone(device, repeats: int = 20) -> dict[str, float]:
    """Seconds of the camera branch on its own, on FPN maps of a 400 x 600 batch of 4:
    ``infer``: encoder + gating of the 5 levels without gradients; ``train``: the same
    forward plus its backward (gradients for the maps and the encoder)."""
    import torch

    model = _build("raw-cam", "resnet18", device)
    bb = model.frcnn.backbone
    shapes = {k: (BATCH, 256, max(1, 104 // 2 ** i), max(1, 152 // 2 ** i))
              for i, k in enumerate(["0", "1", "2", "3", "pool"])}
    feats = {k: torch.rand(*s, device=device) for k, s in shapes.items()}
    grads = {k: torch.rand(*s, device=device) for k, s in shapes.items()}
    cams = torch.tensor(CAMERAS, device=device)
    from detector.model.backbone import channel_gate

    out = {}
    with torch.no_grad():
        _sync(device)
        t0 = time.perf_counter()
        for _ in range(repeats):
            scale, _ = bb.encoder(cams)
            _ = {k: channel_gate(f.clone(), scale) for k, f in feats.items()}
        _sync(device)
        clone = time.perf_counter() - t0
        t0 = time.perf_counter()
        for _ in range(repeats):
            _ = {k: f.clone() for k, f in feats.items()}
        _sync(device)
        out["infer"] = (clone - (time.perf_counter() - t0)) / repeats
    leaf = {k: f.clone().requires_grad_(True) for k, f in feats.items()}
    _sync(device)
    t0 = time.perf_counter()
    for _ in range(repeats):
        scale, _ = bb.encoder(cams)
        gated = [channel_gate(leaf[k], scale) for k in shapes]
        torch.autograd.backward(gated, [grads[k] for k in shapes])
    _sync(device)
    out["train"] = (time.perf_counter() - t0) / repeats
    return out


def make_full_size_dng(folder: Path) -> Path:
    """A PASCAL-RAW-sized RGGB DNG (4012 x 6034, 12 bit) with some structure."""
    import numpy as np

    from synth.sensor.dng import write_dng  # benchmark helper only; detector never imports synth

    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[0:4012, 0:6034]
    base = 400 + 1500 * (0.5 + 0.5 * np.sin(xx / 300.0) * np.cos(yy / 200.0))
    mosaic = np.clip(base + rng.normal(0, 30, base.shape), 0, 4095).astype(np.uint16)
    return write_dng(folder / "pascal-size.dng", mosaic, black_level=0, white_level=4095,
                     iso=400, exposure_time_s=1 / 60, f_number=5.6, focal_length_mm=35,
                     make="NIKON CORPORATION", model="NIKON D3200")


def bench_raw_vs_rgb_path(path: Path, backbone: str, repeats: int, device) -> dict:
    import numpy as np
    import rawpy
    import torch
    from PIL import Image

    from detector.data.camera import camera_vector
    from detector.data.rawio import downsample_raw_file
    from detector.engine.predict import fit_crop
    from rawsight_format.rawmeta import read_raw_metadata

    raw_model = _build("raw-cam", backbone, device).eval()
    rgb_model = _build("rgb", backbone, device).eval()
    meta = read_raw_metadata(path)
    crop = fit_crop((int(meta.height), int(meta.width)), 10, (6, 6, 16, 18))
    out = {"raw": {"decode+downsample": [], "detect": []},
           "rgb": {"decode+isp": [], "resize": [], "detect": []}}

    def raw_path():
        t0 = time.perf_counter()
        img = downsample_raw_file(path, factor=10, crop=crop)
        x = torch.from_numpy(np.clip(img.mosaic / img.white_level, 0, 1))[None].to(device)
        cam = torch.tensor(camera_vector(img.camera, where=str(path))[None],
                           dtype=torch.float32, device=device)
        t1 = time.perf_counter()
        raw_model.detect([x], cam)
        _sync(device)
        t2 = time.perf_counter()
        return t1 - t0, t2 - t1, tuple(x.shape[-2:])

    def rgb_path(size):
        t0 = time.perf_counter()
        with rawpy.imread(str(path)) as raw:
            rgb = raw.postprocess()  # LibRaw's full ISP, default settings (AHD demosaic)
        t1 = time.perf_counter()
        small = np.array(Image.fromarray(rgb).resize((size[1], size[0]), Image.BILINEAR))
        x = torch.from_numpy(small).permute(2, 0, 1).float().div(255).to(device)
        t2 = time.perf_counter()
        rgb_model.detect([x])
        _sync(device)
        t3 = time.perf_counter()
        return t1 - t0, t2 - t1, t3 - t2

    _, _, size = raw_path()  # warm-up both
    rgb_path(size)
    for _ in range(repeats):
        a, b, size = raw_path()
        out["raw"]["decode+downsample"].append(a)
        out["raw"]["detect"].append(b)
        c, d, e = rgb_path(size)
        out["rgb"]["decode+isp"].append(c)
        out["rgb"]["resize"].append(d)
        out["rgb"]["detect"].append(e)
    out["size"] = size
    out["source_shape"] = (int(meta.height), int(meta.width))
    return out


def _proc_status_mib(key: str) -> float | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


def _memory_child(kind: str, backbone: str, device_name: str, steps: int, q) -> None:
    """Peak resident memory of training steps, from /proc (VmHWM is per process image;
    ru_maxrss would carry the parent's high-water mark across fork + exec)."""
    import torch

    device = torch.device(device_name)
    model = _build(kind, backbone, device)
    opt = torch.optim.SGD([p for p in model.parameters() if p.requires_grad], lr=1e-4,
                          momentum=0.9)
    images, targets, cameras = _batch(device)
    base = _proc_status_mib("VmRSS")
    try:  # reset the high-water mark to the current RSS (Linux >= 4.0)
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        reset = True
    except OSError:
        reset = False
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    model.train()
    for _ in range(steps):
        _train_step(model, opt, images, targets, cameras)
    peak = _proc_status_mib("VmHWM")
    cuda_peak = torch.cuda.max_memory_allocated(device) if device.type == "cuda" else None
    q.put({"kind": kind, "rss_after_build_mib": base, "peak_rss_mib": peak,
           "hwm_reset": reset,
           "cuda_peak_mib": cuda_peak / 2 ** 20 if cuda_peak is not None else None})


def bench_memory(backbone: str, device, steps: int = 2) -> list[dict]:
    ctx = mp.get_context("spawn")
    results = []
    for kind in ("raw", "raw-cam"):
        q = ctx.Queue()
        p = ctx.Process(target=_memory_child, args=(kind, backbone, str(device), steps, q))
        p.start()
        results.append(q.get())
        p.join()
    return results


def _med(v: list[float]) -> float:
    return statistics.median(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--backbone", default="resnet18",
                    choices=("resnet50", "resnet18", "mobilenet_v3"),
                    help="image branch (default resnet18: resnet50 trains at ~9 s per batch of "
                         "4 on a 2-core CPU)")
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats per figure")
    ap.add_argument("--device", default="auto")
    ap.add_argument("--raw", default=None, help="full-size raw file (default: a synthetic "
                                                "4012 x 6034 DNG)")
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    ap.add_argument("--only", choices=("overhead", "latency", "memory", "step-cost", "amp"),
                    default=None,
                    help="run one part only")
    args = ap.parse_args(argv)

    import torch

    from detector.device import resolve_device

    device = resolve_device(args.device)
    if args.threads:
        torch.set_num_threads(args.threads)
    import os

    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"device {device} ({torch.get_num_threads()} threads), backbone {args.backbone}, "
          f"{args.repeats} repeats, torch {torch.__version__}")

    parts = {args.only} if args.only else {"overhead", "latency", "memory", "step-cost", "amp"}
    if "overhead" in parts:
        _overhead(args, device)
    if "latency" in parts:
        _latency(args, device)
    if "memory" in parts:
        _memory(args, device)
    if "step-cost" in parts:
        _step_cost(args, device)
    if "amp" in parts:
        _amp(args, device)
    return 0


def bench_amp(repeats: int, device) -> dict:
    """Seconds per training step and per inference batch: float32, amp, amp + channels_last."""
    import torch

    from detector.engine.train_step import Stepper, autocast_dtype
    from detector.experiment.presets import get_preset

    opts = dict(get_preset("cpu-small").recipe["model_options"],
                anchor_sizes=[[6], [12], [24], [48], [96]])
    images, targets, cameras = _packed_batch(device)
    runs = {}
    for name, amp, cl in (("float32", False, False), ("amp", True, False),
                          ("amp+channels_last", True, True)):
        model = _build("raw-cam", "resnet18", device, representation="packed", **opts)
        if cl:
            model.to(memory_format=torch.channels_last)
        params = [p for p in model.parameters() if p.requires_grad]
        opt = torch.optim.SGD(params, lr=0.0)
        sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda it: 1.0)
        runs[name] = (model, Stepper(model, opt, sched, params, device=device, amp=amp,
                                     grad_clip=None), amp)
    times = {k: {"train": [], "infer": []} for k in runs}

    def once(name):
        model, stepper, amp = runs[name]
        model.train()
        _sync(device)
        t0 = time.perf_counter()
        stepper.backward(sum(stepper.forward(images, cameras, targets).values()))
        stepper.step()
        _sync(device)
        t1 = time.perf_counter()
        with torch.autocast(device.type, dtype=autocast_dtype(device), enabled=amp):
            model.detect(images, cameras)
        _sync(device)
        return t1 - t0, time.perf_counter() - t1

    for name in runs:
        once(name)  # warm-up
    for _ in range(repeats):
        for name in runs:
            tr, inf = once(name)
            times[name]["train"].append(tr)
            times[name]["infer"].append(inf)
    return times


def _amp(args, device) -> None:
    from detector.engine.train_step import autocast_dtype, cpu_has_native_bf16

    if device.type == "cpu":
        print(f"\nCPU with native bfloat16 (AVX512-BF16 or AMX): {cpu_has_native_bf16()}")
    print(f"\n== 5. mixed precision ({autocast_dtype(device)} autocast on {device.type}): "
          f"cpu-small raw-cam, packed 4 x 100 x 150, batch {BATCH} (median of {args.repeats}, "
          "interleaved)")
    t = bench_amp(args.repeats, device)
    base = {ph: _med(t["float32"][ph]) for ph in ("train", "infer")}
    for name, v in t.items():
        tr, inf = _med(v["train"]), _med(v["infer"])
        print(f"{name:18s} train step {tr:.3f} s ({base['train'] / tr:.2f}x float32's speed), "
              f"inference {inf:.3f} s ({base['infer'] / inf:.2f}x)")


def _packed_batch(device):
    import torch

    g = torch.Generator().manual_seed(0)
    images = [torch.rand(4, 100, 150, generator=g).to(device) for _ in range(BATCH)]
    boxes = torch.tensor([[10.0, 20, 40, 60], [60, 30, 120, 80], [5, 5, 20, 40]], device=device)
    targets = [{"boxes": boxes, "labels": torch.tensor([1, 2, 3], device=device),
                "iscrowd": torch.tensor([0, 0, 1], device=device)} for _ in range(BATCH)]
    return images, targets, torch.tensor(CAMERAS, device=device)


def bench_step_cost(fpn_channels: int, repeats: int, device) -> dict:
    """Full training step vs backbone + FPN forward + backward, and a profile of one step."""
    import torch
    from torch.profiler import profile

    from detector.experiment.presets import get_preset

    opts = dict(get_preset("cpu-small").recipe["model_options"], fpn_channels=fpn_channels,
                anchor_sizes=[[6], [12], [24], [48], [96]])
    model = _build("raw", "resnet18", device, representation="packed", **opts)
    model.train()
    opt = torch.optim.SGD([p for p in model.parameters() if p.requires_grad], lr=0.0)
    images, targets, cameras = _packed_batch(device)
    backbone = model.frcnn.backbone
    padded = model.frcnn.transform(images)[0].tensors

    def trunk_step():
        feats = backbone(padded)
        opt.zero_grad(set_to_none=True)
        sum(f.float().mean() for f in feats.values()).backward()

    def full_step():
        _train_step(model, opt, images, targets, cameras)

    times = {"full": [], "trunk": []}
    full_step(), trunk_step()
    for _ in range(repeats):
        for name, fn in (("full", full_step), ("trunk", trunk_step)):
            _sync(device)
            t0 = time.perf_counter()
            fn()
            _sync(device)
            times[name].append(time.perf_counter() - t0)
    with profile() as prof:
        full_step()
    table = prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=8)
    return {"times": times, "profile": table}


def _step_cost(args, device) -> None:
    print(f"\n== 4. step cost: cpu-small raw model, packed 4 x 100 x 150, batch {BATCH} "
          f"(median of {args.repeats}, interleaved)")
    for width in (256, 128):
        r = bench_step_cost(width, args.repeats, device)
        full, trunk = _med(r["times"]["full"]), _med(r["times"]["trunk"])
        print(f"FPN {width:3d} wide: full training step {full:.3f} s, backbone + FPN forward + "
              f"backward {trunk:.3f} s, ratio {full / trunk:.2f} (target <= 2)")
        if width == 128:
            print("top operators of one full step (torch.profiler, self CPU time):")
            print("\n".join(line for line in r["profile"].splitlines()[:13]))


def _overhead(args, device) -> None:
    print(f"\n== 1. raw vs raw-cam at {H} x {W}, batch {BATCH} (median of {args.repeats}, "
          "interleaved)")
    r = bench_branch_overhead(args.backbone, args.repeats, device)
    for phase in ("train", "infer"):
        ta, tb = r["times"]["raw"][phase], r["times"]["raw-cam"][phase]
        a, b = _med(ta), _med(tb)
        print(f"{phase + ' step' if phase == 'train' else 'inference':14s} raw {a:8.3f} s   "
              f"raw-cam {b:8.3f} s   overhead {100 * (b - a) / a:+6.2f} % (medians); "
              f"fastest {min(ta):.3f} / {min(tb):.3f} s "
              f"= {100 * (min(tb) - min(ta)) / min(ta):+.2f} %; "
              f"slowest {max(ta):.3f} / {max(tb):.3f} s")
    alone = bench_encoder_alone(device)
    train_raw, infer_raw = _med(r["times"]["raw"]["train"]), _med(r["times"]["raw"]["infer"])
    print(f"camera branch alone (encoder + gating the 5 FPN levels of a batch of 4, timed on its "
          f"own): inference {1e3 * alone['infer']:.1f} ms = "
          f"{100 * alone['infer'] / infer_raw:.2f} %"
          f" of raw inference; training (forward + backward) {1e3 * alone['train']:.1f} ms = "
          f"{100 * alone['train'] / train_raw:.2f} % of a raw training step")
    print(f"camera branch parameters {r['encoder_params']:,} of {r['model_params']:,} "
          f"({100 * r['encoder_params'] / r['model_params']:.2f} %)")


def bench_raw_file(raw: str | None, folder: Path) -> Path:
    """The raw file a latency benchmark reads: ``raw`` if given, else a synthetic
    PASCAL-RAW-sized DNG written into ``folder`` (:func:`make_full_size_dng`)."""
    if raw:
        return Path(raw)
    t0 = time.perf_counter()
    path = make_full_size_dng(folder)
    print(f"(wrote a synthetic 4012 x 6034 DNG in {time.perf_counter() - t0:.1f} s)")
    return path


def _latency(args, device) -> None:
    print("\n== 2. full-size raw file -> detections, batch 1 (median)")
    with tempfile.TemporaryDirectory() as tmp:
        path = bench_raw_file(args.raw, Path(tmp))
        p = bench_raw_vs_rgb_path(path, args.backbone, max(1, min(args.repeats, 3)), device)
    raw_total = sum(_med(v) for v in p["raw"].values())
    rgb_total = sum(_med(v) for v in p["rgb"].values())
    print(f"file {path.name}: {p['source_shape'][0]} x {p['source_shape'][1]} photosites -> "
          f"{p['size'][0]} x {p['size'][1]}")
    print("raw path: " + ", ".join(f"{k} {_med(v):.3f} s" for k, v in p["raw"].items())
          + f"  = {raw_total:.3f} s")
    print("RGB path: " + ", ".join(f"{k} {_med(v):.3f} s" for k, v in p["rgb"].items())
          + f"  = {rgb_total:.3f} s")
    pre_raw = _med(p["raw"]["decode+downsample"])
    pre_rgb = _med(p["rgb"]["decode+isp"]) + _med(p["rgb"]["resize"])
    print(f"raw path saves {rgb_total - raw_total:.3f} s per frame ({rgb_total / raw_total:.2f}x "
          f"faster end to end; pre-processing {pre_rgb / pre_raw:.1f}x faster)")


def _memory(args, device) -> None:
    print("\n== 3. peak memory of training (2 steps, batch 4, 400 x 600, child process)")
    for m in bench_memory(args.backbone, device):
        line = (f"{m['kind']:8s} peak RSS {m['peak_rss_mib']:6.0f} MiB during training "
                f"(RSS after building the model {m['rss_after_build_mib']:.0f} MiB; training "
                f"adds {m['peak_rss_mib'] - m['rss_after_build_mib']:.0f} MiB"
                f"{'' if m['hwm_reset'] else ', high-water mark not reset'})")
        if m["cuda_peak_mib"] is not None:
            line += f", CUDA peak allocated {m['cuda_peak_mib']:.0f} MiB"
        print(line)


if __name__ == "__main__":
    sys.exit(main())
