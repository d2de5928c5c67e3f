"""The image path of ``synth generate`` after the renderer, old code path against new, in one
process: CPU seconds per scene (the benchmark's 4 captures) and what changes in the files.

The image path is :func:`synth.dataset.item.write_capture` for each capture of a rendered
scene: the sensor model (``SensorModel.expose``), the ISP rendition (``render_srgb8``) and
the files (DNG, PNGs, XML, JSON meta). The renders come first: scenes ``--first`` ..
``--first + --scenes - 1`` of the benchmark (``datasets/bench.yaml`` +
``bench-camera.yaml``, 300 x 200, ``--spp`` samples, one Dr.Jit thread), saved to
``--renders`` (an ``.npz`` of radiance, instance ids, labels and stats per scene; made when
it does not exist, else read). A replay backend hands them back to the real
:func:`synth.dataset.item.capture_item`, so every capture is the one ``synth generate``
writes (same exposure, same seeds).

Then ``--repeats`` rounds, each writing every scene's captures once with each path, the
order alternating (old, new / new, old) scene by scene, timed with ``time.process_time``
(run it at ``nice -n 10`` with ``OMP_NUM_THREADS=1``). Paths (:data:`PATHS`):

- ``old``: the code before this cut: the Poisson mixture of dark sites summed to the
  plane's largest mean (``poisson_mixture_moments(per_site_range=False)``) and
  ``write_capture`` alone per capture (a new sensor model, fixed patterns and package
  version look-ups for each);
- ``new``: the committed code (``synth.dataset.captures.write_scene_captures``).

Printed: CPU-s per scene of each path (mean over the rounds, and per round), the ratio,
the load average; then which of the items' files differ between the paths (by kind), how
many raw sites differ and by how many stored units (1/16 DN) and rendition pixels by how
many levels.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python benchmarks/bench_image_path.py \\
        --scenes 6 --repeats 3 --renders /tmp/bench_image_path_renders.npz
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import hashlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rawsight_format.atomic import atomic_path

#: The code paths compared (:func:`code_path`).
PATHS = ("old", "new")


@dataclasses.dataclass
class SavedRender:
    """One render as the backend returned it (what :class:`ReplayRenderer` hands back)."""

    radiance: np.ndarray
    instances: np.ndarray
    labels: list
    stats: dict


class ReplayRenderer:
    """A render backend that returns saved renders, one per scene, in order of the calls."""

    def __init__(self, renders: list[SavedRender], width: int, height: int):
        self.renders = list(renders)
        self.width, self.height = width, height

    def render(self, scene, *, width, height, spp, seed):
        if (width, height) != (self.width, self.height):
            raise RuntimeError("the replay backend holds only full-size renders (metering "
                               "pre-renders are not saved)")
        return self.renders.pop(0)


def bench_job(spp: int):
    from synth.dataset.item import build_job

    return build_job(sensor=str(ROOT / "datasets/bench-camera.yaml"),
                     config_path=str(ROOT / "datasets/bench.yaml"), width=300, height=200,
                     spp=spp, seed=0, captures_per_scene=4)


def make_renders(job, indices, path: Path) -> None:
    """Render the scenes (one Dr.Jit thread) and save them to ``path`` (``.npz``)."""
    import drjit as dr

    from synth.dataset.item import capture_item, renderer_for

    dr.set_thread_count(1)
    renderer = renderer_for(None, job.scene_config)
    arrays = {}
    for i in indices:
        c = capture_item(job, i, renderer)
        arrays[f"radiance_{i}"] = c.radiance.astype(np.float32)
        arrays[f"instances_{i}"] = c.instances.astype(np.uint16)
        arrays[f"labels_{i}"] = np.frombuffer(json.dumps(c.labels).encode(), np.uint8)
        arrays[f"stats_{i}"] = np.frombuffer(json.dumps(c.stats).encode(), np.uint8)
    with atomic_path(path, ".tmp.npz") as tmp:
        np.savez(tmp, **arrays)


def load_captures(job, indices, path: Path) -> list:
    """The captures of the saved renders, made by :func:`capture_item` (replayed)."""
    from synth.dataset.item import capture_item

    with np.load(path, allow_pickle=False) as z:
        renders = [SavedRender(z[f"radiance_{i}"], z[f"instances_{i}"],
                               json.loads(z[f"labels_{i}"].tobytes()),
                               json.loads(z[f"stats_{i}"].tobytes())) for i in indices]
    replay = ReplayRenderer(renders, job.width, job.height)
    return [capture_item(job, i, replay) for i in indices]


@contextlib.contextmanager
def code_path(name: str):
    """Within: ``synth generate``'s image path as ``name`` (:data:`PATHS`) has it."""
    from synth.sensor import photosites

    saved = photosites.poisson_mixture_moments
    if name == "old":
        photosites.poisson_mixture_moments = functools.partial(saved, per_site_range=False)
    try:
        yield
    finally:
        photosites.poisson_mixture_moments = saved


def write_scene(job, capture, out: Path, mosaics: dict, path: str) -> None:
    """Every capture of one scene: ``new`` through :func:`write_scene_captures` (what
    :func:`synth.dataset.captures.make_scene` calls), ``old`` as ``make_scene`` did before
    issue 24's cuts (``write_capture`` alone for each capture: a sensor model, its fixed
    patterns and the package versions made again per capture). The mosaics are kept in
    ``mosaics`` by id."""
    from synth.dataset.captures import capture_exposure, capture_id, write_scene_captures
    from synth.dataset.item import item_id, write_capture
    from synth.dataset.writer import DatasetWriter
    from synth.sensor.model import SensorModel

    writer = DatasetWriter(out)
    expose = SensorModel.expose
    k = job.captures_per_scene

    def keep(self, *args, where="radiance", **kwargs):
        frame = expose(self, *args, where=where, **kwargs)
        mosaics[where.split()[1]] = frame.mosaic  # "item ID radiance"
        return frame

    SensorModel.expose = keep
    try:
        if path == "new":
            write_scene_captures(job, capture, writer, range(k))
            return
        for j in range(k):
            choice = capture_exposure(job, capture, j)
            write_capture(job, capture, writer, capture_id(capture.index, j, k), iso=choice.iso,
                          exposure_time_s=choice.exposure_time_s, f_number=choice.f_number,
                          sensor_key=() if j == 0 else (j,), exposure_record=choice.to_dict(),
                          extra_meta={"capture": {"scene_id": item_id(capture.index),
                                                  "index": j, "count": k}})
    finally:
        SensorModel.expose = expose


def file_digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def png_pixels(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(path.read_bytes())) as im:
        return np.asarray(im).astype(np.int64)


def report_differences(outs: dict[str, Path], mosaics: dict[str, dict]) -> None:
    """Which files of the two paths differ, and by how much (raw sites, rendition pixels)."""
    a, b = (file_digests(outs[name]) for name in PATHS)
    for name, files in zip(PATHS, (a, b)):
        whole = hashlib.sha256(json.dumps(files, sort_keys=True).encode()).hexdigest()
        print(f"  {name}: {len(files)} files, SHA-256 of their digests {whole[:16]}")
    differ = sorted(k for k in a if a.get(k) != b.get(k))
    kinds = {}
    for name in a:
        kind = name.split("/")[0]
        kinds.setdefault(kind, [0, 0])
        kinds[kind][0] += 1
        kinds[kind][1] += name in differ
    print("  files differing old vs new: " + ", ".join(
        f"{kind} {n_diff}/{n}" for kind, (n, n_diff) in sorted(kinds.items())))
    sites = [int((mosaics["old"][i] != mosaics["new"][i]).sum()) for i in mosaics["old"]]
    deltas = [int(np.abs(mosaics["old"][i].astype(np.int64) - mosaics["new"][i]).max())
              for i in mosaics["old"]]
    total = sum(m.size for m in mosaics["old"].values())
    print(f"  raw mosaics: {sum(sites)} of {total} sites differ in {sum(s > 0 for s in sites)} "
          f"of {len(sites)} captures; largest difference {max(deltas)} stored units "
          f"(1/16 DN)")
    pixels, levels = 0, 0
    for name in differ:
        if name.startswith("rgb/"):
            d = np.abs(png_pixels(outs["old"] / name) - png_pixels(outs["new"] / name))
            pixels += int((d.max(axis=-1) > 0).sum())
            levels = max(levels, int(d.max()))
    print(f"  renditions: {pixels} pixels differ, by at most {levels} levels of 255")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=6)
    ap.add_argument("--first", type=int, default=1, help="first benchmark scene index")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--renders", type=Path,
                    default=Path(tempfile.gettempdir()) / "bench_image_path_renders.npz",
                    help="saved renders (.npz); made when missing")
    args = ap.parse_args()
    job = bench_job(args.spp)
    indices = list(range(args.first, args.first + args.scenes))
    if not args.renders.exists():
        c0 = time.process_time()
        make_renders(job, indices, args.renders)
        print(f"rendered scenes {indices} ({args.spp} spp) in {time.process_time() - c0:.1f} "
              f"CPU-s -> {args.renders}")
    captures = load_captures(job, indices, args.renders)
    work = Path(tempfile.mkdtemp(prefix="bench_image_path_"))
    outs = {name: work / name for name in PATHS}
    mosaics = {name: {} for name in PATHS}
    for name in PATHS:  # warm-up: imports, first-call costs
        with code_path(name):
            write_scene(job, captures[0], outs[name], mosaics[name], name)
    cpu = {name: [] for name in PATHS}
    load0 = os.getloadavg()
    for rep in range(args.repeats):
        totals = dict.fromkeys(PATHS, 0.0)
        for s, capture in enumerate(captures):
            order = PATHS if (rep + s) % 2 == 0 else PATHS[::-1]
            for name in order:
                with code_path(name):
                    c0 = time.process_time()
                    write_scene(job, capture, outs[name], mosaics[name], name)
                    totals[name] += time.process_time() - c0
        for name in PATHS:
            cpu[name].append(totals[name] / len(captures))
    load1 = os.getloadavg()
    print(f"bench_image_path: scenes {indices} of the benchmark at 300 x 200, {args.spp} spp, "
          f"{job.captures_per_scene} captures per scene, {args.repeats} rounds, paths "
          f"alternated; load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end "
          f"({os.cpu_count()} CPUs)")
    for name in PATHS:
        print(f"  {name:<4} CPU-s per scene {np.mean(cpu[name]):.3f} (rounds: "
              f"{', '.join(f'{c:.3f}' for c in cpu[name])})")
    print(f"  new / old: {np.mean(cpu['new']) / np.mean(cpu['old']):.3f} "
          f"({np.mean(cpu['old']) - np.mean(cpu['new']):.3f} CPU-s per scene less)")
    report_differences(outs, mosaics)
    return 0


if __name__ == "__main__":
    sys.exit(main())
