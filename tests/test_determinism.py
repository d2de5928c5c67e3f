"""Same seed, same bytes: across processes, kernel-cache states, worker and thread counts
and restarts (issue 11, part 4; docs/rendering.md, "Same seed, same bytes").

Each dataset is made by ``synth generate`` in processes of its own, so that process-level
state differs between the runs compared: Dr.Jit's kernel cache (a fresh ``DRJIT_CACHE_DIR``
for the first run: kernels compiled, not loaded), thread start-up, the Dr.Jit thread count
(``--workers 2`` gives each worker one thread) and, for the killed run, which item a
process renders first. The settings expose both sources that were found: every item
rebuilds Embree's BVH (schedule-dependent on several threads), and 50 spp at 96 x 64 gives
25 samples per pixel and part, so that pixels' samples straddle Dr.Jit's 16,384-lane blocks
(schedule-dependent atomic film sums). Before the fix the two-worker run differed from the
one-process run in 2 of 3 items (998 and 3514 of 6144 sites, up to 53 DN) and the
thread-count test failed every time; the cold / warm / resumed comparisons alone caught it
only in some trials (a race).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
N = 3
#: Procedural scenes (scenes/street.yaml), named: without --config an installed asset
#: library would choose scenes/street-library.yaml.
SETTINGS = ["--n", str(N), "--width", "96", "--height", "64", "--spp", "50", "--seed", "12",
            "--config", str(ROOT / "scenes" / "street.yaml"), "--quiet"]


def generate(out: Path, cache: Path, *extra: str) -> subprocess.CompletedProcess:
    """``synth generate`` with :data:`SETTINGS` (and ``extra``) into ``out``, in a new
    process whose Dr.Jit kernel cache is ``cache``."""
    env = {**os.environ, "DRJIT_CACHE_DIR": str(cache)}
    cmd = [sys.executable, "-m", "synth.cli", "generate", *SETTINGS, *extra, "--out", str(out)]
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300,
                          check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


def tree_bytes(folder: Path) -> dict[str, bytes]:
    """Every file of a dataset folder (hidden files aside) by relative path."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not any(part.startswith(".") for part in p.relative_to(folder).parts)}


def assert_same_bytes(a: Path, b: Path) -> None:
    ta, tb = tree_bytes(a), tree_bytes(b)
    assert sorted(ta) == sorted(tb)
    assert len([k for k in ta if k.startswith("raw/")]) == N
    differ = [k for k in ta if ta[k] != tb[k]]
    assert not differ, f"{len(differ)} of {len(ta)} files differ: {differ}"


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """A run on an empty kernel cache, one on the cache it filled, one in two workers."""
    base = tmp_path_factory.mktemp("determinism")
    cache = base / "drjit-cache"
    cache.mkdir()
    out = {"cache": cache}
    for name, extra in (("cold", ()), ("warm", ()), ("workers", ("--workers", "2"))):
        out[name] = base / name
        generate(out[name], cache, *extra)
        if name == "cold":
            assert any(cache.iterdir()), "the cold run compiled no kernels into DRJIT_CACHE_DIR"
    return out


def test_repeated_runs_cold_then_warm_kernel_cache_give_the_same_bytes(runs):
    assert_same_bytes(runs["cold"], runs["warm"])


def test_two_worker_processes_give_the_bytes_of_one_process(runs):
    assert_same_bytes(runs["warm"], runs["workers"])


def test_a_killed_and_resumed_run_gives_the_bytes_of_an_uninterrupted_one(runs, tmp_path):
    out = tmp_path / "killed"
    env = {**os.environ, "DRJIT_CACHE_DIR": str(runs["cache"])}
    cmd = [sys.executable, "-m", "synth.cli", "generate", *SETTINGS, "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    first = out / "meta" / "000000.json"  # written last: item 0 is committed
    deadline = time.time() + 120
    while not first.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait() == -signal.SIGKILL, "the run finished before it could be killed"
    assert first.exists() and not (out / "manifest.json").exists()
    resumed = generate(out, runs["cache"])
    assert " kept" in resumed.stdout and " 0 kept" not in resumed.stdout, resumed.stdout
    assert_same_bytes(runs["warm"], out)


def test_the_radiance_does_not_depend_on_the_thread_count():
    """One process, one scene rendered on 2, 1 and 2 Dr.Jit threads, with another scene in
    between each time so that the template is refilled and Embree's BVH rebuilt. 25 samples
    per pixel and part: many pixels straddle a 16,384-lane block."""
    import drjit as dr

    from synth.dataset.item import build_job, sample_item_scene
    from synth.render.renderer import Renderer

    job = build_job(width=96, height=64, spp=50, seed=12)
    renderer = Renderer.from_config(job.scene_config, denoise=False)
    scene, other = (sample_item_scene(job, i)[1] for i in (0, 1))
    images = []
    default = dr.thread_count()
    try:
        for threads in (2, 1, 2):
            dr.set_thread_count(threads)
            renderer.render(other, width=96, height=64, spp=2, seed=1)
            res = renderer.render(scene, width=96, height=64, spp=50, seed=3)
            assert not res.stats["reused_scene"] and dr.thread_count() == threads
            images.append(res.radiance.view(np.uint32))
    finally:
        dr.set_thread_count(default)
    assert all(np.array_equal(images[0], im) for im in images[1:])


def test_significand_rounding_bounds_and_stability():
    from synth.render.renderer import SIGNIFICANT_BITS, round_significand

    x = np.random.default_rng(0).lognormal(0.0, 4.0, 20000).astype(np.float32)
    y = round_significand(x)
    rel = np.abs(y.astype(np.float64) - x) / x
    assert rel.max() <= 2.0 ** -(SIGNIFICANT_BITS + 1)
    assert np.array_equal(round_significand(y), y)  # idempotent
    # One ulp up or down keeps the rounded value unless x sits next to a rounding boundary.
    moved = np.concatenate([np.nextafter(x, np.float32(np.inf)), np.nextafter(x, np.float32(0))])
    kept = round_significand(moved) == np.concatenate([y, y])
    assert kept.mean() > 1 - 4 * 2.0 ** (SIGNIFICANT_BITS - 23)
