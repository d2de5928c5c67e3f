"""Speed of the detector's data path, measured side by side in one run.

1. ``downsample_bayer`` on a PASCAL-RAW-sized 4012 x 6034 uint16 mosaic, against one full
   read of the array (``mosaic.sum()``); target: within 4x of that read.
2. ``downsample_bayer`` against the plain-loop reference on a 212 x 334 crop.
3. Dataset loading, images per second on one worker (in-process and through a DataLoader
   with one worker process), for a prepared-PASCAL-RAW-like dataset (400 x 600 float32
   .npy) and a synthetic one (400 x 600 DNG), per representation; target at least 10x the
   fastest CPU training step rate (R18-FPN, ~0.36 s per image: 2.8 images/s).
4. The cost of issue 21's levers per image (``--only levers``): milliseconds per item on a
   benchmark-sized (200 x 300) dataset with instance masks and noise profiles, packed,
   for flip alone (today's default), each lever with flip, and all of them, side by side;
   paste and reexpose at their default probability 0.5 and always on.

Run: ``.venv/bin/python benchmarks/bench_data.py`` (prints figures; about a minute).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from detector.data.bayer import downsample_bayer, downsample_bayer_loop

TRAIN_STEP_S_PER_IMAGE = 0.36  # fastest CPU training configuration in the team brief


def timeit(fn, repeat: int = 9) -> float:
    """Median wall time of ``fn()`` in seconds (one warm-up call first)."""
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench_downsample() -> None:
    rng = np.random.default_rng(0)
    mosaic = rng.integers(0, 4096, (4012, 6034), dtype=np.uint16)
    t_sum = timeit(lambda: mosaic.sum())
    t_ds = timeit(lambda: downsample_bayer(mosaic))
    print("downsample_bayer, 4012 x 6034 uint16 -> 400 x 600 RGGB")
    print(f"  mosaic.sum()        {t_sum * 1e3:8.2f} ms")
    print(f"  downsample_bayer    {t_ds * 1e3:8.2f} ms")
    print(f"  ratio to one read   {t_ds / t_sum:8.2f} x   (target <= 4)")

    crop = mosaic[:212, :334]
    t_fast = timeit(lambda: downsample_bayer(crop), repeat=21)
    t_loop = timeit(lambda: downsample_bayer_loop(crop), repeat=3)
    same = np.allclose(downsample_bayer(crop), downsample_bayer_loop(crop), rtol=1e-6)
    print("downsample_bayer vs the loop reference, 212 x 334 crop -> 20 x 30")
    print(f"  vectorised          {t_fast * 1e3:8.3f} ms")
    print(f"  loop                {t_loop * 1e3:8.1f} ms")
    print(f"  speed-up            {t_loop / t_fast:8.0f} x   (same result: {same})")


def _rate(ds, n_epochs: int = 2, workers: int = 0) -> float:
    from torch.utils.data import DataLoader

    from detector.data.dataset import collate

    if workers == 0:
        def run():
            for i in range(len(ds)):
                ds[i]
    else:
        loader = DataLoader(ds, batch_size=1, num_workers=workers, collate_fn=collate,
                            persistent_workers=True, prefetch_factor=4)

        def run():
            for _ in loader:
                pass
    run()  # warm-up (file cache, worker start)
    t = time.perf_counter()
    for _ in range(n_epochs):
        run()
    return n_epochs * len(ds) / (time.perf_counter() - t)


def bench_loading() -> None:
    import torch
    from fixtures_canonical import make_canonical_dataset

    from detector.data.augment import default_train_transforms
    from detector.data.dataset import RawDetectionDataset

    torch.set_num_threads(1)
    target = 10 / TRAIN_STEP_S_PER_IMAGE
    print(f"dataset loading, 400 x 600, images/s on one worker (target >= {target:.0f}: "
          f"10 x 1/{TRAIN_STEP_S_PER_IMAGE} s)")
    with tempfile.TemporaryDirectory() as tmp:
        npy = make_canonical_dataset(Path(tmp) / "npy", n=24, size=(400, 600),
                                     source="pascalraw", raw_format="npy")
        dng = make_canonical_dataset(Path(tmp) / "dng", n=24, size=(400, 600),
                                     source="synth", raw_format="dng")
        for name, root in (("prepared .npy", npy), ("synthetic .dng", dng)):
            for rep in ("mosaic", "packed", "rgb"):
                ds = RawDetectionDataset(root, rep)
                r0 = _rate(ds)
                print(f"  {name:15s} {rep:7s} in-process {r0:7.0f} /s", end="")
                if rep == "mosaic":
                    aug = RawDetectionDataset(root, rep, transforms=default_train_transforms())
                    print(f"   + flip {_rate(aug):7.0f} /s", end="")
                    print(f"   DataLoader(1 worker) {_rate(ds, workers=1):7.0f} /s", end="")
                print()


def bench_levers() -> None:
    import torch
    from fixtures_canonical import make_masked_dataset

    from detector.data.dataset import RawDetectionDataset
    from detector.data.recipe import train_transforms

    torch.set_num_threads(1)
    always = {"paste_probability": 1.0, "reexpose_probability": 1.0}
    cases = [("flip (today)", "flip", {}), ("jitter,flip", "jitter,flip", {}),
             ("paste,flip", "paste,flip", {}), ("paste,flip p=1", "paste,flip", always),
             ("reexpose,flip", "reexpose,flip", {}),
             ("reexpose,flip p=1", "reexpose,flip", always),
             ("all four", "flip,jitter,paste,reexpose", {}),
             ("all four p=1", "flip,jitter,paste,reexpose", always)]
    print("issue 21 levers, packed 4 x 100 x 150 (200 x 300 mosaic), ms per image in-process")
    with tempfile.TemporaryDirectory() as tmp:
        root = make_masked_dataset(Path(tmp) / "masked", n=16, size=(200, 300))
        base = None
        for name, spec, opts in cases:
            ds = RawDetectionDataset(root, "packed", transforms=train_transforms(spec, opts))
            ms = 1e3 / _rate(ds, n_epochs=3)
            base = base or ms
            print(f"  {name:20s} {ms:7.2f} ms   {ms / base:5.2f} x flip")


if __name__ == "__main__":
    if "--only" in sys.argv and sys.argv[-1] == "levers":
        bench_levers()
    else:
        bench_downsample()
        bench_loading()
        bench_levers()
