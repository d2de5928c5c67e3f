"""Images per CPU-minute of ``synth generate`` for K = 1 and K = 4 ``--captures-per-scene``.

One render gives K raw captures (``synth/dataset/captures.py``): the renderer is ~99 % of an image's
cost, so K = 4 should make nearly 4x the images for the same CPU time. Both runs render the
same scenes (same ``--seed``, ``--n``) in fresh folders, one after the other in this run,
after a warm-up run (the Dr.Jit kernel cache is warm for both). CPU time is that of the
``synth generate`` child processes (``resource.getrusage(RUSAGE_CHILDREN)``, user + system),
start-up included, as a user runs it; one thread each (``DRJIT_NUM_THREADS=1``,
``OMP_NUM_THREADS=1``) so that the figure is per core.

    .venv/bin/python benchmarks/bench_captures.py [--scenes 3] [--width 96 --height 64 --spp 4]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_generate(out: Path, n: int, k: int, width: int, height: int, spp: int, seed: int
                 ) -> tuple[float, float]:
    """CPU seconds (children, user + system) and wall seconds of one ``synth generate``."""
    synth = str(Path(sys.executable).with_name("synth"))
    cmd = [synth, "generate", "--n", str(n), "--captures-per-scene", str(k), "--out", str(out),
           "--width", str(width), "--height", str(height), "--spp", str(spp),
           "--seed", str(seed), "--quiet", "--config", str(ROOT / "scenes" / "street.yaml")]
    env = {**os.environ, "DRJIT_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=3, help="scenes (renders) per run (default 3)")
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=64)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_captures_"))
    try:
        run_generate(tmp / "warmup", 1, 1, args.width, args.height, args.spp, args.seed + 1)
        rows = []
        for k in (1, 4):
            cpu, wall = run_generate(tmp / f"k{k}", args.scenes, k, args.width, args.height,
                                     args.spp, args.seed)
            images = len(list((tmp / f"k{k}" / "raw").glob("*.dng")))
            if images != args.scenes * k:
                raise SystemExit(f"K = {k}: expected {args.scenes * k} images, found {images}")
            rows.append((k, images, cpu, wall))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"synth generate --n {args.scenes} --captures-per-scene K, {args.width}x{args.height} "
          f"{args.spp} spp, one thread, start-up included (CPU time of the child processes)")
    print(f"  {'K':>2} {'images':>6} {'CPU s':>8} {'wall s':>8} {'images / CPU-min':>17}")
    for k, images, cpu, wall in rows:
        print(f"  {k:>2} {images:>6} {cpu:8.2f} {wall:8.2f} {images / (cpu / 60.0):17.2f}")
    (_, i1, c1, _), (_, i4, c4, _) = rows
    print(f"  K = 4 gives {(i4 / c4) / (i1 / c1):.2f}x the images per CPU-minute of K = 1 "
          f"(CPU per scene: K = 1 {c1 / args.scenes:.2f} s, K = 4 {c4 / args.scenes:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
