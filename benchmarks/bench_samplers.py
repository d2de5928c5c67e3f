"""Are Mitsuba's samplers usable for the renderer, and what noise do they leave?

For each sampler (``render.sampler``: independent, multijitter, stratified, orthogonal,
ldsampler), in a process of its own, all side by side:

1. the sample count Mitsuba actually takes for a requested power of two
   (``set_sample_count(n)`` then ``sample_count()``): every ``mi.render`` call must keep
   its power-of-two count (``synth.render.determinism.spp_chunks``), or a pixel's samples
   straddle Dr.Jit's blocks and the bytes depend on thread scheduling;
2. renders of one benchmark scene (``datasets/bench.yaml``, scene ``--scene``, small size,
   no denoising) at ``--spp`` with seeds 0..3 and at 2 x ``--spp`` with seed 0: the
   images must differ between sample counts and between seeds (a sampler that ignores
   the call's count gives identical images);
3. bias: the image-mean luminance of the four seeds' mean against an independent-sampler
   reference of ``--ref-spp`` samples (z = difference / standard error from the seeds'
   spread), and the median per-pixel relative error of one render against the reference;
4. the raw noise floor (``render.noise_floor.raw``, two parts with independent seeds, as
   the renderer measures it) at ``--spp`` and 2 x ``--spp``.

With ``--depths 3,4``: renders with those ``max_depth`` values at ``--ref-spp`` against
the reference (the config's ``max_depth``, 5): the change of the image-mean luminance
(the energy that shorter paths lose) and per pixel.

    .venv/bin/python benchmarks/bench_samplers.py [--spp 16 --width 96 --height 64] [--depths 3,4]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SAMPLER_NAMES = ("independent", "multijitter", "stratified", "orthogonal", "ldsampler")
REF_SEED = 1000


def child(args) -> int:
    """One sampler (or the reference): counts, renders saved to ``args.out``, JSON last."""
    from synth.dataset.item import build_job, sample_item_scene
    from synth.render.renderer import Renderer
    from synth.units import luminance_cd_m2

    c0 = time.process_time()
    job = build_job(sensor=str(ROOT / "datasets/bench-camera.yaml"),
                    config_path=str(ROOT / "datasets/bench.yaml"), width=args.width,
                    height=args.height, spp=args.spp, seed=0, captures_per_scene=1)
    _seed, scene = sample_item_scene(job, args.scene)
    depth = int(args.sampler.split("-")[1]) if args.sampler.startswith("depth-") else None
    name = "independent" if args.sampler == "reference" or depth else args.sampler
    overrides = {"max_depth": depth} if depth else {}
    renderer = Renderer.from_config(job.scene_config, denoise=False, sampler=name, **overrides)
    mi = renderer.mi
    sampler = mi.load_dict({"type": name, "sample_count": 4})
    counts = {}
    for n in (1, 2, 4, 8, 16, 32, 64):
        sampler.set_sample_count(n)
        counts[n] = int(sampler.sample_count())
    # the references' seed is none of the tested renders' (0..3)
    runs = ([(args.ref_spp, REF_SEED)] if args.sampler == "reference" or depth else
            [(args.spp, s) for s in range(4)] + [(2 * args.spp, 0)])
    images, floors = {}, {}
    for spp, seed in runs:
        res = renderer.render(scene, width=args.width, height=args.height, spp=spp, seed=seed)
        images[f"{spp}_{seed}"] = luminance_cd_m2(res.radiance.astype(np.float64))
        floors[f"{spp}_{seed}"] = (res.stats["noise_floor"]["raw"] or {}).get("median_rel_error")
        geometry = res.instances > 0
    np.savez(args.out, geometry=geometry, **images)
    Path(args.out + ".json").write_text(json.dumps(
        {"counts": counts, "floors": floors, "cpu_s": time.process_time() - c0}))
    return 0


def report_depths(args, results: dict, arrays: dict) -> None:
    """Shorter paths against the reference (max_depth from the config, 5): the energy lost."""
    ref = arrays["reference"][f"{args.ref_spp}_{REF_SEED}"]
    geo = arrays["reference"]["geometry"] & (ref > 0)
    for name in sorted(k for k in results if k.startswith("depth-")):
        img = arrays[name][f"{args.ref_spp}_{REF_SEED}"]
        rel = (img[geo].mean() - ref[geo].mean()) / ref[geo].mean()
        px = (img[geo] - ref[geo]) / ref[geo]
        print(f"  {name} (independent, {args.ref_spp} spp) against the reference: image-mean "
              f"luminance {100 * rel:+.2f} %, per pixel median {100 * np.median(px):+.2f} % "
              f"(10th / 90th percentile {100 * np.percentile(px, 10):+.1f} / "
              f"{100 * np.percentile(px, 90):+.1f} %, two renders' noise included), "
              f"{results[name]['cpu_s']:.1f} CPU-s vs the reference's "
              f"{results['reference']['cpu_s']:.1f}")


def report(args, results: dict, arrays: dict) -> None:
    ref = arrays["reference"][f"{args.ref_spp}_{REF_SEED}"]
    geo = arrays["reference"]["geometry"] & (ref > 0)
    n = args.spp
    print(f"bench_samplers: benchmark scene {args.scene}, {args.width} x {args.height}, no "
          f"denoising; reference: independent, {args.ref_spp} spp; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"  {'sampler':<12} {'count taken for 1,2,4,...,64':<30} {'differs':<17} "
          f"{'mean Y vs ref':<18} {'err vs ref':<10} {'raw floor':<17} CPU-s")
    print(f"  {'':<12} {'':<30} {'spp  seed':<17} {f'{n} spp x4 seeds':<18} "
          f"{f'{n} spp':<10} {f'{n} / {2 * n} spp':<17}")
    for name in SAMPLER_NAMES:
        if name not in results or name not in arrays:
            continue
        res, arr = results[name], arrays[name]
        one = arr[f"{n}_0"]
        by_spp = bool(np.any(one != arr[f"{2 * n}_0"]))
        by_seed = bool(np.any(one != arr[f"{n}_1"]))
        means = np.array([arr[f"{n}_{s}"][geo].mean() for s in range(4)])
        rel = (means.mean() - ref[geo].mean()) / ref[geo].mean()
        se = means.std(ddof=1) / np.sqrt(len(means)) / ref[geo].mean()
        err = float(np.median(np.abs(one[geo] - ref[geo]) / ref[geo]))
        counts = ",".join(str(res["counts"][k]) for k in sorted(res["counts"], key=int))
        f1, f2 = res["floors"][f"{n}_0"], res["floors"][f"{2 * n}_0"]
        print(f"  {name:<12} {counts:<30} {by_spp!s:<6}{by_seed!s:<11} "
              f"{100 * rel:+6.2f}% z {rel / se if se > 0 else float('nan'):+5.1f}   "
              f"{err:.4f}     {f1:.4f} / {f2:.4f}   {res['cpu_s']:.1f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samplers", default=",".join(SAMPLER_NAMES))
    ap.add_argument("--depths", default="", help="also max_depth values (e.g. 3,4) at "
                    "--ref-spp against the reference")
    ap.add_argument("--scene", type=int, default=1)
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=64)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--ref-spp", type=int, default=256)
    ap.add_argument("--sampler", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.sampler:
        return child(args)
    names = (["reference"] + [s for s in args.samplers.split(",") if s]
             + [f"depth-{d}" for d in args.depths.split(",") if d])
    tmp = Path(tempfile.mkdtemp(prefix="bench_samplers_"))
    procs = {}
    for name in names:  # side by side, one process each
        cmd = [sys.executable, __file__, "--sampler", name, "--out", str(tmp / f"{name}.npz"),
               "--scene", str(args.scene), "--width", str(args.width), "--height",
               str(args.height), "--spp", str(args.spp), "--ref-spp", str(args.ref_spp)]
        procs[name] = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, text=True)
    results, arrays = {}, {}
    for name, proc in procs.items():
        out, err = proc.communicate()
        if proc.returncode != 0:
            print(f"{name} failed:\n{err[-3000:]}", file=sys.stderr)
            continue
        results[name] = json.loads(Path(str(tmp / f"{name}.npz") + ".json").read_text())
        # Mitsuba's warnings (e.g. a sample count it rounds) go to stdout / stderr
        results[name]["warnings"] = sorted({x.strip()[:160] for x in (out + err).splitlines()
                                            if "WARN" in x or "Warn" in x})
        arrays[name] = np.load(tmp / f"{name}.npz")
    if "reference" not in results:
        return 1
    report(args, results, arrays)
    report_depths(args, results, arrays)
    for name, res in results.items():
        for w in res["warnings"]:
            print(f"  {name} warned: {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
