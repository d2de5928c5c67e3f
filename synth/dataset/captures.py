"""Several raw captures of one render (``synth generate --captures-per-scene K``).

The renderer is ~99 % of an item's cost; the sensor model and the writing are cheap. So one
render of scene ``i`` gives ``K`` captures, each with its own exposure decision:

- ids: ``K = 1`` keeps the plain ids (``000012``); ``K > 1`` names capture ``j`` of scene
  ``i`` ``{i:06d}_c{j}`` (``000012_c0`` .. ``000012_c3``). Every meta file records
  ``capture: {scene_id, index, count}``; the train/test split is drawn over scenes, so all
  captures of one scene fall in the same split (:meth:`DatasetWriter.finalize` ``groups``).
- capture 0 is the render's own exposure (exactly what ``K = 1`` makes); capture ``j >= 1``
  draws its EV compensation, program shift and auto-ISO (auto mode; fixed / sampled modes
  sample ISO and time) from ``SeedSequence(item_seed, spawn_key=(STREAM_CAPTURE, j))`` and
  its sensor noise from ``(STREAM_SENSOR, j)``: a function of the scene seed and ``j`` only.
- the aperture and the focal length are the render's (depth of field would need another
  render): in auto mode a program shift then trades time against ISO
  (:func:`synth.sensor.exposure.locked_aperture_exposure`).
- motion blur: the render's sub-frames integrate capture 0's exposure time; captures with
  other times keep that blur (the light they collect does follow their own time).
- resume, ``--workers`` and ``--ray`` run one task per scene that still misses captures; it
  renders once and writes only the missing ones, so a partly written scene finishes to the
  bytes an uninterrupted run gives (each capture's bytes depend on its seeds and the render).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..render.backend import RenderBackend
from ..sensor.exposure import ExposureChoice, choose_exposure, locked_aperture_exposure
from ..sensor.model import SensorModel
from .item import (
    Capture,
    Job,
    capture_item,
    item_id,
    limit_threads,
    renderer_for,
    software_versions,
    stream_rng,
    write_capture,
)
from .writer import DatasetWriter

STREAM_CAPTURE = 4


def capture_id(scene_index: int, capture: int, captures_per_scene: int) -> str:
    """``000012`` for one capture per scene, else ``000012_c2``.

    >>> capture_id(12, 0, 1), capture_id(12, 2, 4)
    ('000012', '000012_c2')
    """
    base = item_id(scene_index)
    return base if captures_per_scene == 1 else f"{base}_c{capture}"


def dataset_ids(n_scenes: int, captures_per_scene: int) -> list[tuple[str, int, int]]:
    """``(id, scene index, capture index)`` of every capture, in dataset order."""
    return [(capture_id(i, j, captures_per_scene), i, j)
            for i in range(n_scenes) for j in range(captures_per_scene)]


def capture_exposure(job: Job, first: Capture, j: int) -> ExposureChoice:
    """The exposure of capture ``j`` of a rendered scene ``first``."""
    if j == 0:
        return first.exposure
    rng = stream_rng(first.seed, STREAM_CAPTURE, j)
    cam = first.scene.camera
    base: ExposureChoice = first.exposure
    if job.exposure.mode == "auto":
        choice = locked_aperture_exposure(base.metered_luminance_cd_m2, job.profile,
                                          cam.focal_length_mm, base.f_number, job.exposure, rng)
        return dataclasses.replace(choice, details={**base.details, **choice.details})
    choice = choose_exposure(job.exposure, job.profile, focal_length_mm=cam.focal_length_mm,
                             scene_f_number=base.f_number,
                             scene_exposure_time_s=base.exposure_time_s, rng=rng)
    return dataclasses.replace(choice, f_number=base.f_number,
                               details={"aperture": "locked to the render's (capture 0)"})


@dataclass(frozen=True)
class SceneTask:
    """Render scene ``index`` once and write its ``captures`` (the missing ones)."""

    job: Job
    out_dir: str
    index: int
    captures: tuple[int, ...]
    threads: int | None = None


def make_scene(task: SceneTask, renderer: RenderBackend | None = None) -> dict[str, Any]:
    """Render one scene and write the captures the task asks for (every runner's function)."""
    limit_threads(task.threads)
    t0 = time.perf_counter()
    job = task.job
    first = capture_item(job, task.index, renderer_for(renderer, job.scene_config))
    t1 = time.perf_counter()
    ids, objects = write_scene_captures(job, first, DatasetWriter(task.out_dir), task.captures)
    t2 = time.perf_counter()
    return {"id": item_id(task.index), "ids": ids, "objects": objects,
            "render_s": t1 - t0, "write_s": t2 - t1}


def write_scene_captures(job: Job, first: Capture, writer: DatasetWriter,
                         captures: Sequence[int]) -> tuple[list[str], int]:
    """Write captures ``captures`` of the rendered scene ``first``: their ids and the
    number of objects written. The captures share one sensor model (its fixed patterns
    drawn once) and one software record: what does not change between them."""
    k = job.captures_per_scene
    model = SensorModel(job.profile)
    software = software_versions(first.stats)
    ids, objects = [], 0
    for j in captures:
        choice = capture_exposure(job, first, j)
        cid = capture_id(first.index, j, k)
        record = write_capture(
            job, first, writer, cid, iso=choice.iso, exposure_time_s=choice.exposure_time_s,
            f_number=choice.f_number, sensor_key=() if j == 0 else (j,),
            exposure_record=choice.to_dict(),
            extra_meta={"capture": {"scene_id": item_id(first.index), "index": j, "count": k}},
            model=model, software=software)
        ids.append(cid)
        objects += len(record["objects"])
    return ids, objects
