"""Does pinning Dr.Jit's LLVM target change the renderer's bytes on this machine?

Renders one benchmark scene (``datasets/bench.yaml`` + ``bench-camera.yaml``, scene
``--scene``, small size, no denoising) in one process per target, each with a Dr.Jit
kernel cache of its own (cold: every kernel compiled for that target), the target set
through ``RAWSIGHT_LLVM_TARGET`` (:mod:`synth.render.llvm_target`): the host's default,
and each ``--targets`` entry. Prints, against the first (the default), how many radiance
values (after the renderer's 12-bit rounding, as the sensor model sees them) and
instance-id pixels differ, the largest relative difference, and each process's CPU
seconds. A target that gives the default's bytes on this CPU is a candidate to pin across
CPUs; one that differs shows how much code generation moves the image.

    .venv/bin/python benchmarks/bench_llvm_target.py [--targets x86-64-v3:8,x86-64-v3:4]
"""

from __future__ import annotations

import argparse
import hashlib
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


def child(args) -> int:
    """One target: render, save the arrays to ``args.out``, JSON on stdout's last line."""
    import dataclasses

    from synth.dataset.item import build_job, sample_item_scene
    from synth.render.llvm_target import llvm_target
    from synth.render.renderer import Renderer

    c0 = time.process_time()
    job = build_job(sensor=str(ROOT / "datasets/bench-camera.yaml"),
                    config_path=str(ROOT / "datasets/bench.yaml"), width=args.width,
                    height=args.height, spp=args.spp, seed=0, captures_per_scene=1)
    job = dataclasses.replace(job)
    _seed, scene = sample_item_scene(job, args.scene)
    renderer = Renderer.from_config(job.scene_config, denoise=False)
    res = renderer.render(scene, width=args.width, height=args.height, spp=args.spp, seed=7)
    np.savez(args.out, radiance=res.radiance, instances=res.instances)
    import drjit as dr

    print(json.dumps({"target": llvm_target(dr), "cpu_s": time.process_time() - c0,
                      "sha256": hashlib.sha256(res.radiance.tobytes()).hexdigest()[:16],
                      "calls": res.stats["mitsuba_render_calls"]}))
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--targets", default="x86-64-v3:8,x86-64-v3:4")
    ap.add_argument("--scene", type=int, default=1)
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=64)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--out", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args)
    targets = [""] + [t for t in args.targets.split(",") if t]
    tmp = Path(tempfile.mkdtemp(prefix="bench_llvm_target_"))
    procs = []
    for k, target in enumerate(targets):  # side by side: one process per target
        env = {**os.environ, "RAWSIGHT_LLVM_TARGET": target,
               "DRJIT_CACHE_DIR": str(tmp / f"cache{k}")}
        cmd = [sys.executable, __file__, "--child", "--out", str(tmp / f"t{k}.npz"),
               "--scene", str(args.scene), "--width", str(args.width),
               "--height", str(args.height), "--spp", str(args.spp)]
        procs.append(subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
    results, failed = [], []
    for target, proc in zip(targets, procs, strict=True):
        out, err = proc.communicate()
        if proc.returncode != 0:  # e.g. a target whose kernels LLVM cannot compile
            failed.append((target, err.strip().splitlines()[-1:] or ["?"]))
            results.append(None)
            continue
        results.append(json.loads(out.strip().splitlines()[-1]))
    if results[0] is None:
        print(f"the default target failed: {failed[0][1]}", file=sys.stderr)
        return 1
    for target, last in failed:
        print(f"  {target}: failed ({last[0][:300]})")
    kept = [k for k, r in enumerate(results) if r is not None]
    targets, results = [targets[k] for k in kept], [results[k] for k in kept]
    arrays = [np.load(tmp / f"t{k}.npz") for k in kept]
    print(f"bench_llvm_target: benchmark scene {args.scene}, {args.width} x {args.height}, "
          f"{args.spp} spp, no denoising, cold kernel cache per process; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    base = arrays[0]
    for target, res, arr in zip(targets, results, arrays, strict=True):
        rad, ids = arr["radiance"], arr["instances"]
        diff = rad != base["radiance"]
        rel = np.abs(rad.astype(np.float64) - base["radiance"]) / np.maximum(
            np.abs(base["radiance"].astype(np.float64)), 1e-30)
        t = res["target"]
        print(f"  {target or 'default':<14} cpu {t['cpu']}, width {t['vector_width']}, "
              f"features {len(t['features'].split(',')) if t['features'] else 'none (the CPU name)'}"
              f"; radiance sha256 "
              f"{res['sha256']}: {int(diff.sum())} of {diff.size} values differ from the "
              f"default (max rel. {float(rel.max()):.2e}, mean rel. {float(rel.mean()):.2e}), "
              f"{int((ids != base['instances']).sum())} id pixels; {res['cpu_s']:.1f} CPU-s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
