"""Speed of the raw-data side of ``synth`` (figures and ratios measured side by side).

1. Sensor model + ISP + DNG/PNG/label/meta writing of one image, as a share of its render
   time (target: under 10 %), at the dataset size (default 600 x 400, 64 spp).
2. An ISO sweep of 5 values versus 5 independent generates of the same scenes (target: the
   sweep at least 3x cheaper), in-process with one renderer so that only the work differs.
3. ``--workers 2`` versus ``--workers 1`` throughput of ``synth generate`` (processes
   included, as a user runs it).

    .venv/bin/python benchmarks/bench_sensor.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def bench_share(width: int, height: int, spp: int, tmp: Path) -> None:
    from synth.dataset.item import build_job, capture_item, write_capture
    from synth.dataset.writer import DatasetWriter
    from synth.render.renderer import Renderer
    from synth.sensor.isp import render_srgb8
    from synth.sensor.model import CameraSettings, SensorModel

    job = build_job(width=width, height=height, spp=spp, seed=0)
    renderer = Renderer.from_config(job.scene_config)
    t0 = time.perf_counter()
    cap = capture_item(job, 0, renderer)
    t_render = time.perf_counter() - t0
    model = SensorModel(job.profile)
    cam = CameraSettings(cap.exposure.iso, cap.exposure.exposure_time_s, cap.exposure.f_number,
                         cap.scene.camera.focal_length_mm)
    import numpy as np

    reps = 5

    def timed(fn):
        fn(-1)  # warm: imports, caches
        t = time.perf_counter()
        for k in range(reps):
            fn(k)
        return (time.perf_counter() - t) / reps

    frame = model.expose(cap.radiance, cam, np.random.default_rng(0), cfa_pattern="RGGB")
    rgb = render_srgb8(frame.mosaic, black_level=frame.black_level, white_level=frame.white_level,
                       as_shot_neutral=job.profile.as_shot_neutral,
                       color_matrix=job.profile.color_matrix)
    t_sensor = timed(lambda k: model.expose(cap.radiance, cam, np.random.default_rng(k + 1),
                                            cfa_pattern="RGGB"))
    t_isp = timed(lambda k: render_srgb8(frame.mosaic, black_level=frame.black_level,
                                         white_level=frame.white_level,
                                         as_shot_neutral=job.profile.as_shot_neutral,
                                         color_matrix=job.profile.color_matrix))
    writer = DatasetWriter(tmp / "share")
    t_write = timed(lambda k: writer.write_item(
        f"w{k + 1:05d}", mosaic=frame.mosaic, cfa_pattern="RGGB", black_level=frame.black_level,
        white_level=frame.white_level, camera=cam.to_dict(), objects=cap.labels,
        meta={"seed": 0}, rgb=rgb, make=job.profile.make, model=job.profile.model,
        color_matrix=job.profile.color_matrix, as_shot_neutral=job.profile.as_shot_neutral))
    t_all = timed(lambda k: write_capture(job, cap, writer, f"c{k + 1:05d}", iso=cam.iso,
                                          exposure_time_s=cam.exposure_time_s,
                                          f_number=cam.f_number))
    print(f"[1] one {width}x{height} image, {spp} spp, variant {cap.stats.get('variant')}")
    print(f"    render (incl. scene build, denoise, labels)  {t_render:8.2f} s")
    print(f"    sensor model                                 {t_sensor * 1e3:8.1f} ms")
    print(f"    ISP (demosaic, WB, matrix, sRGB)             {t_isp * 1e3:8.1f} ms")
    print(f"    DNG + PNG + VOC + meta writing               {t_write * 1e3:8.1f} ms")
    print(f"    sensor + writing, share of render            {100 * (t_sensor + t_write) / t_render:8.2f} %  (target < 10 %)")
    print(f"    whole write_capture (sensor+ISP+writing)     {t_all * 1e3:8.1f} ms = "
          f"{100 * t_all / t_render:.2f} % of render")


def bench_sweep(width: int, height: int, spp: int, scenes: int, tmp: Path) -> None:
    from synth.dataset.generate import generate_dataset
    from synth.dataset.item import build_job
    from synth.dataset.sweep import SweepSpec, sweep
    from synth.render.renderer import Renderer

    isos = (100.0, 200.0, 400.0, 800.0, 1600.0)
    job = build_job(width=width, height=height, spp=spp, seed=0)
    renderer = Renderer.from_config(job.scene_config)
    # Warm up once (Mitsuba kernels, the denoiser and demosaicing imports) so neither
    # side of the comparison pays the one-off costs.
    generate_dataset(build_job(width=16, height=16, spp=1, seed=99), tmp / "warm", 1,
                     renderer=renderer, progress=False)
    calls0 = renderer.render_calls
    t0 = time.perf_counter()
    sweep(job, SweepSpec("iso", isos, base_exposure_time_s=1 / 250, base_f_number=8.0),
          tmp / "sweep", scenes, renderer=renderer, progress=False)
    t_sweep = time.perf_counter() - t0
    sweep_calls = renderer.render_calls - calls0
    t0 = time.perf_counter()
    calls0 = renderer.render_calls
    import yaml

    for iso in isos:
        cfg = tmp / f"iso{iso:g}.yaml"
        cfg.write_text(yaml.safe_dump({"exposure": {"mode": "fixed", "iso": iso,
                                                    "exposure_time_s": 1 / 250, "f_number": 8.0}}))
        j = build_job(width=width, height=height, spp=spp, seed=0, config_path=cfg)
        generate_dataset(j, tmp / f"gen{iso:g}", scenes, renderer=renderer, progress=False)
    t_gen = time.perf_counter() - t0
    gen_calls = renderer.render_calls - calls0
    print(f"[2] ISO sweep of {len(isos)} values vs {len(isos)} generates, {scenes} scenes, "
          f"{width}x{height} {spp} spp")
    print(f"    sweep        {t_sweep:8.2f} s  ({sweep_calls} render calls)")
    print(f"    5 generates  {t_gen:8.2f} s  ({gen_calls} render calls)")
    print(f"    sweep is {t_gen / t_sweep:.2f}x cheaper  (target >= 3x)")


def bench_workers(width: int, height: int, spp: int, n: int, tmp: Path) -> None:
    synth = str(Path(sys.executable).with_name("synth"))
    times = {}
    for w in (1, 2):
        out = tmp / f"w{w}"
        cmd = [synth, "generate", "--n", str(n), "--out", str(out), "--width", str(width),
               "--height", str(height), "--spp", str(spp), "--workers", str(w), "--quiet",
               "--config", str(Path(__file__).resolve().parents[1] / "scenes" / "street.yaml")]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        times[w] = time.perf_counter() - t0
    print(f"[3] synth generate --n {n} {width}x{height} {spp} spp on {os.cpu_count()} CPUs "
          "(process start-up included)")
    for w, t in times.items():
        print(f"    --workers {w}  {t:8.2f} s  {n / t:6.3f} items/s")
    print(f"    workers 2 / workers 1 throughput: {times[1] / times[2]:.2f}x")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_sensor_"))
    try:
        if args.quick:
            bench_share(160, 120, 8, tmp)
            bench_sweep(64, 48, 4, 1, tmp)
            bench_workers(64, 48, 4, 2, tmp)
        else:
            bench_share(600, 400, 64, tmp)
            bench_sweep(160, 120, 16, 2, tmp)
            bench_workers(160, 120, 16, 4, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
