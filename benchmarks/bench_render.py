"""Speed and noise floor of ``synth render`` (figures and ratios measured side by side).

1. Seconds per image at 600 x 400 (default street config), 16 and 64 spp, with
   ``llvm_ad_rgb`` and ``scalar_rgb`` in the same run on the same scenes; the first
   (kernel-compiling) render of each variant is reported apart. Targets: llvm at least 4x
   faster than scalar; time outside ``mi.render`` (scene build, labels, file writing)
   under 10 % of the total.
2. The cost of denoising (Open Image Denoise, 1 or 3 passes).
3. The Monte Carlo noise floor (median per-pixel relative error, two independent half
   renders) raw at 16 / 64 spp and denoised at 64 spp, and the ISO above which sensor
   noise dominates it, for a PASCAL-RAW-like pixel (assumptions printed).

4. Textures (issue 22): render time per scene of textured scenes (``textures:`` on, the
   same scenes otherwise) against the flat ones, same resolution and spp, in one run:
   flat, textured, flat again (a block each, one renderer per block after a warm-up render
   of a scene outside the timed set, since a renderer holds one template), the ratio
   over the mean of the two flat blocks (load drift shows as their difference).

    .venv/bin/python benchmarks/bench_render.py [--quick] [--width 600 --height 400]
    .venv/bin/python benchmarks/bench_render.py --textures-only --width 240 --height 160 --spp 16
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# PASCAL-RAW-like pixel (Nikon D3200), from scenes/sensors/nikon-d3200.yaml when present.
WHITE_E_AT_BASE = 23440.0  # electrons at the white level, ISO 100
READ_PRE_E, READ_POST_E_AT_BASE = 2.0, 4.2  # e-; the post-amplifier part scales as 100/ISO
MID_GREY_OF_WHITE = 10.0 / 78.0  # ISO 12232: mid-tone exposure 10/S vs saturation 78/S
MEDIAN_ABS_OVER_SIGMA = 0.6745  # Gaussian: median |e| = 0.6745 sigma


def load_pixel_model() -> str:
    global WHITE_E_AT_BASE, READ_PRE_E, READ_POST_E_AT_BASE
    path = ROOT / "scenes" / "sensors" / "nikon-d3200.yaml"
    try:
        import yaml

        prof = yaml.safe_load(path.read_text())
        gain = float(prof["conversion_gain_dn_per_e_at_base_iso"]["value"])
        white = float(prof["white_level_dn"]["value"]) - float(prof["black_level_dn"]["value"])
        WHITE_E_AT_BASE = white / gain
        rn = prof["read_noise_e"]["value"]
        READ_PRE_E, READ_POST_E_AT_BASE = float(rn["pre_amplifier"]), float(rn["post_amplifier_at_base_iso"])
        return f"from {path.relative_to(ROOT)}"
    except Exception as exc:  # the benchmark still runs with the stated defaults
        return f"built-in defaults ({type(exc).__name__} reading the profile)"


def sensor_median_rel_error(iso: float, photosites: int) -> float:
    """Median relative error of a mid-grey pixel at ``iso`` (shot + read noise), averaged
    over ``photosites`` photosites (the paper's 10x Bayer downsampling: 25 for R/B)."""
    n_e = MID_GREY_OF_WHITE * WHITE_E_AT_BASE * 100.0 / iso
    read = math.hypot(READ_PRE_E, READ_POST_E_AT_BASE * 100.0 / iso)
    return MEDIAN_ABS_OVER_SIGMA * math.sqrt(n_e + read ** 2) / n_e / math.sqrt(photosites)


def crossover_iso(render_rel: float | None, photosites: int) -> str:
    """ISO above which the sensor's noise exceeds the render's (same statistic)."""
    if render_rel is None:
        return "n/a"
    if sensor_median_rel_error(100.0, photosites) >= render_rel:
        return "<=100 (always)"
    lo, hi = 100.0, 1e7
    if sensor_median_rel_error(hi, photosites) < render_rel:
        return ">1e7"
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        if sensor_median_rel_error(mid, photosites) >= render_rel:
            hi = mid
        else:
            lo = mid
    return f"{hi:.0f}"


def pick_scenes(cfg, kinds, limit):
    from synth.scene import sample_scene

    out = {}
    for seed in range(200):
        s = sample_scene(cfg, np.random.default_rng(seed), seed=seed)
        if s.lighting.kind in kinds and s.lighting.kind not in out:
            out[s.lighting.kind] = (seed, s)
        if len(out) == min(limit, len(kinds)):
            break
    return [out[k] for k in kinds if k in out]


def timed_render(renderer, scene, seed, width, height, spp, out_dir):
    from synth.render.renderer import write_render

    c0 = time.process_time()
    t0 = time.perf_counter()
    res = renderer.render(scene, width=width, height=height, spp=spp, seed=seed)
    t1 = time.perf_counter()
    write_render(res, scene, out_dir)
    t2 = time.perf_counter()
    s = res.stats
    total = (t1 - t0) + (t2 - t1)
    return {"total": total, "cpu": time.process_time() - c0, "render": s["seconds_render"], "build": s["seconds_build"],
            "labels": s["seconds_labels"], "write": t2 - t1, "denoise": s["seconds_denoise"],
            "noise": s["noise_floor"], "subframes": s["subframes"]}


def textures_ratio(width: int, height: int, spp: int, seeds: list[int]) -> dict:
    """Seconds (wall and CPU) per scene, flat / textured / flat, and the ratio (part 4)."""
    import dataclasses
    import gc

    from synth.render.renderer import Renderer
    from synth.render.variant import choose_variant
    from synth.scene import sample_scene, validate_config

    cfg = validate_config({"textures": {"atlas_size": 1024}})
    scenes = [sample_scene(cfg, np.random.default_rng(sd), seed=sd) for sd in [99] + seeds]
    blocks = {}
    for name in ("flat", "textured", "flat again"):
        r = Renderer(choose_variant(override="llvm_ad_rgb"), denoise=False)
        textured = name == "textured"
        todo = [s if textured else dataclasses.replace(s, textures=None) for s in scenes]
        r.render(todo[0], width=width, height=height, spp=spp, seed=0)  # warm-up: kernels
        wall, cpu = [], []
        for s in todo[1:]:
            c0, t0 = time.process_time(), time.perf_counter()
            r.render(s, width=width, height=height, spp=spp, seed=int(s.seed))
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        blocks[name] = (sum(wall) / len(wall), sum(cpu) / len(cpu))
        print(f"  {name:<11} {blocks[name][0]:7.2f} s wall, {blocks[name][1]:7.2f} CPU-s per scene "
              f"(load average {os.getloadavg()[0]:.1f})")
        del r
        gc.collect()
    flat_wall = (blocks["flat"][0] + blocks["flat again"][0]) / 2
    flat_cpu = (blocks["flat"][1] + blocks["flat again"][1]) / 2
    ratio = {"wall": blocks["textured"][0] / flat_wall, "cpu": blocks["textured"][1] / flat_cpu}
    print(f"  textured / flat: {ratio['wall']:.2f}x wall, {ratio['cpu']:.2f}x CPU time "
          f"({width} x {height}, {spp} spp, scenes {seeds}; goal of issue 22: at most 2x)")
    return ratio


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--width", type=int, default=600)
    ap.add_argument("--height", type=int, default=400)
    ap.add_argument("--quick", action="store_true", help="300 x 200, fewer scenes")
    ap.add_argument("--textures-only", action="store_true",
                    help="only part 4: textured against flat scenes")
    ap.add_argument("--spp", type=int, default=16, help="spp of part 4")
    ap.add_argument("--texture-scenes", type=int, default=3, help="scenes of part 4")
    args = ap.parse_args()
    if args.quick:
        args.width, args.height = 300, 200
    if args.textures_only:
        print(f"bench_render, textures: {args.width} x {args.height}, {args.spp} spp, llvm_ad_rgb, "
              f"no denoising; {os.cpu_count()} CPUs")
        textures_ratio(args.width, args.height, args.spp, list(range(args.texture_scenes)))
        return 0
    from synth.render.renderer import Renderer
    from synth.render.variant import choose_variant
    from synth.scene import load_scene_config

    source = load_pixel_model()
    cfg = load_scene_config()
    kinds = ("sunsky", "night") if args.quick else ("sunsky", "overcast", "night")
    scenes = pick_scenes(cfg, kinds, len(kinds))
    W, H = args.width, args.height
    print(f"bench_render: {W} x {H}, default street config, scenes (seed: lighting) "
          f"{', '.join(f'{sd}: {s.lighting.kind}' for sd, s in scenes)}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs "
          "(a shared machine inflates every figure; the ratios are measured side by side)")
    tmp = Path(tempfile.mkdtemp(prefix="bench_render_"))
    rows = {}
    noise = {}
    for variant in ("llvm_ad_rgb", "scalar_rgb"):
        choice = choose_variant(override=variant)
        r = Renderer(choice, denoise=False)
        if r.variant != variant:
            print(f"  {variant}: not available ({r.choice.reason}); skipped")
            continue
        t0 = time.perf_counter()
        r.render(scenes[0][1], width=W, height=H, spp=1, seed=0)
        first = time.perf_counter() - t0
        print(f"  {variant}: first render (1 spp, builds the scene template and compiles or "
              f"loads kernels): {first:.2f} s")
        for spp in (16, 64):
            res = [timed_render(r, s, sd, W, H, spp, tmp / f"{variant}-{spp}-{sd}") for sd, s in scenes]
            rows[(variant, spp)] = res
            for (sd, _), x in zip(scenes, res, strict=True):
                if variant == "llvm_ad_rgb":
                    noise[(sd, spp, "raw")] = (x["noise"].get("raw") or {}).get("median_rel_error")
        del r
        import gc

        gc.collect()

    def mean(xs):
        return sum(xs) / len(xs)

    print("\n  s/image (mean over scenes)   wall total  CPU-s total   in mi.render   outside "
          "(build+labels+write)")
    for (variant, spp), res in rows.items():
        tot = mean([x["total"] for x in res])
        cpu = mean([x["cpu"] for x in res])
        ren = mean([x["render"] for x in res])
        out = mean([x["build"] + x["labels"] + x["write"] for x in res])
        print(f"  {variant:<12} {spp:>3} spp      {tot:8.2f}   {cpu:9.2f}   {ren:10.2f}     "
              f"{out:6.3f} s = {100 * out / tot:4.1f} %")
    for spp in (16, 64):
        if ("llvm_ad_rgb", spp) in rows and ("scalar_rgb", spp) in rows:
            a = mean([x["total"] for x in rows[("scalar_rgb", spp)]])
            b = mean([x["total"] for x in rows[("llvm_ad_rgb", spp)]])
            ac = mean([x["cpu"] for x in rows[("scalar_rgb", spp)]])
            bc = mean([x["cpu"] for x in rows[("llvm_ad_rgb", spp)]])
            print(f"  speed-up llvm_ad_rgb over scalar_rgb at {spp} spp: {a / b:.2f}x wall, "
                  f"{ac / bc:.2f}x CPU time (target >= 4x: {'met' if a / b >= 4 else 'NOT met'})")
    worst = max(100 * mean([x["build"] + x["labels"] + x["write"] for x in res]) /
                mean([x["total"] for x in res]) for res in rows.values())
    print(f"  largest share outside mi.render: {worst:.1f} % (target < 10 %: "
          f"{'met' if worst < 10 else 'NOT met'})")

    # Denoising: cost and residual noise (llvm, 64 spp).
    print("\n  denoising at 64 spp (llvm_ad_rgb), Open Image Denoise 'high' with albedo + normal:")
    r = Renderer(choose_variant(override="llvm_ad_rgb"), denoise=True, measure_denoised_noise=True)
    r.render(scenes[0][1], width=W, height=H, spp=1, seed=0)
    den = [timed_render(r, s, sd, W, H, 64, tmp / f"den-{sd}") for sd, s in scenes]
    r.measure_denoised_noise = False
    den1 = [timed_render(r, s, sd, W, H, 64, tmp / f"den1-{sd}") for sd, s in scenes]
    for label, res in (("denoise + measure its noise (3 passes)", den), ("denoise only (1 pass)", den1)):
        tot = mean([x["total"] for x in res])
        d = mean([x["denoise"] for x in res])
        out = mean([x["build"] + x["labels"] + x["write"] + x["denoise"] for x in res])
        print(f"    {label:<40} {d:5.2f} s; outside mi.render incl. denoising {100 * out / tot:4.1f} %")
    for (sd, _), x in zip(scenes, den, strict=True):
        noise[(sd, 64, "denoised")] = (x["noise"].get("denoised") or {}).get("median_rel_error")

    print("\n  noise floor (median per-pixel relative error over geometry pixels) and the ISO "
          "above which sensor noise dominates it")
    print(f"  pixel model ({source}): {WHITE_E_AT_BASE:.0f} e- at white at ISO 100, read noise "
          f"sqrt({READ_PRE_E}^2 + ({READ_POST_E_AT_BASE} * 100/ISO)^2) e-, an 18 % grey exposed to "
          f"{100 * MID_GREY_OF_WHITE:.1f} % of white (ISO 12232), shot + read noise only")
    print(f"  sensor at ISO 100: {100 * sensor_median_rel_error(100, 1):.2f} % per photosite, "
          f"{100 * sensor_median_rel_error(100, 25):.2f} % for a 10x-downsampled site (25 "
          f"photosites averaged)")
    print("  scene (seed)      raw 16 spp  raw 64 spp  denoised 64   ISO crossover, 10x site "
          "(raw 64 / denoised)   native photosite (raw 64 / denoised)")
    for sd, s in scenes:
        r16, r64, d64 = noise.get((sd, 16, "raw")), noise.get((sd, 64, "raw")), noise.get((sd, 64, "denoised"))

        def pct(v):
            return "   n/a" if v is None else f"{100 * v:6.2f}%"

        print(f"  {s.lighting.kind:<9} ({sd:>3})   {pct(r16)}    {pct(r64)}    {pct(d64)}      "
              f"{crossover_iso(r64, 25):>8} / {crossover_iso(d64, 25):<8}              "
              f"{crossover_iso(r64, 1):>8} / {crossover_iso(d64, 1)}")
    print("\n  textures: render time per scene, textured against flat (same scenes)")
    textures_ratio(W, H, 16, [sd for sd, _ in scenes])
    print(f"\n  files written under {tmp}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
