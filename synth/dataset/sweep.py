"""Sweeps: the same scenes under each value of one camera setting (``synth sweep``).

``DIR/<param>=<value>/`` is one canonical dataset per value, all with the same item ids
(scene ``i`` is item ``i`` of ``synth generate`` with the same seed and config).

- ``iso`` and ``exposure_time_s``: each scene is rendered **once** and the sensor model is
  applied per value (render once, expose many times). The render's motion blur is that of
  the base exposure time; ``rerender`` renders per value so blur follows exposure time.
- ``f_number`` and ``focal_length_mm`` change the image itself (depth of field, field of
  view): re-rendered per value.
- ``pair``: exposure time and ISO move together at constant brightness
  (``t * ISO = t_base * ISO_base``), the noise-versus-blur trade-off: with ``--param iso``
  the values are ISOs, with ``--param exposure_time_s`` exposure times.

Settings not swept are held at a base: ``base_iso`` (default the config's fixed ISO or the
profile's base ISO), ``base_exposure_time_s`` and ``base_f_number`` (default the config's
fixed values or the scene's own camera). No auto exposure, so each value's effect is
isolated. Sensor noise of value ``v`` comes from the item seed and ``param=v``, so a value's
dataset does not depend on which other values are in the sweep.
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from rawsight_format.camera import CAMERA_KEYS, parse_camera_value
from rawsight_format.jsonio import write_json

from ..errors import InputError
from ..library.credits import write_dataset_credits
from ..render.backend import RenderBackend
from ..sensor.model import SensorModel
from .generate import STATE_FILE, check_output_folder, prepare_folder
from .item import (
    Job,
    capture_item,
    item_id,
    limit_threads,
    renderer_for,
    sample_item_scene,
    worker_renderer,
    write_capture,
)
from .runner import import_ray, run_tasks
from .writer import DatasetWriter

SWEEP_PARAMS = CAMERA_KEYS
SWEEP_FILE = "sweep.json"


def parse_values(text: str | Sequence[float], param: str) -> tuple[float, ...]:
    """``"100,400,1600"`` -> ``(100.0, 400.0, 1600.0)``; positive, finite, distinct.

    >>> parse_values("1/100, 0.02", "exposure_time_s")
    (0.01, 0.02)
    """
    items = text.split(",") if isinstance(text, str) else list(text)
    out = [parse_camera_value(item.strip() if isinstance(item, str) else item, param, "--values")
           for item in items if not (isinstance(item, str) and not item.strip())]
    if not out:
        raise InputError("--values: give at least one value")
    if len(set(out)) != len(out):
        raise InputError("--values: values must be distinct")
    return tuple(out)


def value_dir(param: str, value: float) -> str:
    """Folder name of one value: ``iso=400``, ``exposure_time_s=0.01``."""
    return f"{param}={value:g}"


def value_key(param: str, value: float) -> int:
    return zlib.crc32(f"{param}={value!r}".encode())


@dataclass(frozen=True)
class SweepSpec:
    param: str
    values: tuple[float, ...]
    pair: bool = False
    rerender: bool = False
    base_iso: float | None = None
    base_exposure_time_s: float | None = None
    base_f_number: float | None = None

    def __post_init__(self):
        if self.param not in SWEEP_PARAMS:
            raise InputError(f"--param must be one of {', '.join(SWEEP_PARAMS)}, got {self.param!r}")
        if self.pair and self.param not in ("iso", "exposure_time_s"):
            raise InputError("--pair moves exposure time and ISO together: use it with "
                             "--param iso or --param exposure_time_s")

    @property
    def renders_per_value(self) -> bool:
        return self.param in ("f_number", "focal_length_mm") or self.rerender

    def to_dict(self) -> dict[str, Any]:
        return {"param": self.param, "values": list(self.values), "pair": self.pair,
                "rerender": self.renders_per_value,
                "base": {"iso": self.base_iso, "exposure_time_s": self.base_exposure_time_s,
                         "f_number": self.base_f_number}}


def check_spec(spec: SweepSpec, job: Job) -> None:
    """Fail before rendering when values (or bases) leave the sensor/lens limits."""
    model = SensorModel(job.profile)
    p = job.profile
    for name, v in (("--base-iso", spec.base_iso),):
        if v is not None:
            try:
                model.check_iso(v)
            except InputError as exc:
                raise InputError(f"{name}: {exc}") from None
    if spec.base_exposure_time_s is not None:
        try:
            model.check_exposure_time(spec.base_exposure_time_s)
        except InputError as exc:
            raise InputError(f"--base-exposure-time-s: {exc}") from None
    for v in spec.values:
        try:
            if spec.param == "iso":
                model.check_iso(v)
            elif spec.param == "exposure_time_s":
                model.check_exposure_time(v)
            elif spec.param == "f_number":
                lo, hi = min(p.lens_f_number_min), max(p.lens_f_number_max)
                if not lo <= v <= hi:
                    raise InputError(f"F-number {v:g} is outside the {p.lens_name or p.name} "
                                     f"lens range f/{lo:g}..f/{hi:g}")
            elif spec.param == "focal_length_mm":
                lo, hi = p.lens_focal_length_mm
                if not lo <= v <= hi:
                    raise InputError(f"focal length {v:g} mm is outside the "
                                     f"{p.lens_name or p.name} lens range {lo:g}..{hi:g} mm")
        except InputError as exc:
            raise InputError(f"--values: {exc}") from None


def base_settings(spec: SweepSpec, job: Job, scene) -> dict[str, float]:
    rule = job.exposure
    fixed = rule.mode == "fixed"

    def pick(given, rule_value, default):
        if given is not None:
            return float(given)
        if fixed and rule_value is not None:
            return float(rule_value.values[0])
        return float(default)

    cam = scene.camera
    return {"iso": pick(spec.base_iso, rule.iso, job.profile.iso_base),
            "exposure_time_s": pick(spec.base_exposure_time_s, rule.exposure_time_s,
                                    cam.exposure_time_s),
            "f_number": pick(spec.base_f_number, rule.f_number, cam.f_number),
            "focal_length_mm": float(cam.focal_length_mm)}


def value_settings(spec: SweepSpec, base: dict[str, float], value: float) -> dict[str, float]:
    s = dict(base)
    s[spec.param] = float(value)
    if spec.pair and spec.param == "iso":
        s["exposure_time_s"] = base["exposure_time_s"] * base["iso"] / value
    elif spec.pair and spec.param == "exposure_time_s":
        s["iso"] = base["iso"] * base["exposure_time_s"] / value
    return s


@dataclass(frozen=True)
class SweepTask:
    job: Job
    spec: SweepSpec
    out_dir: str
    index: int
    threads: int | None = None


def make_sweep_scene(task: SweepTask, renderer: RenderBackend | None = None) -> dict[str, Any]:
    """All values of one scene: one render (ISO / exposure) or one per value."""
    limit_threads(task.threads)
    job, spec = task.job, task.spec
    iid = item_id(task.index)
    writers = {v: DatasetWriter(Path(task.out_dir) / value_dir(spec.param, v)) for v in spec.values}
    missing = [v for v in spec.values if not writers[v].is_complete(iid)]
    if not missing:
        return {"id": iid, "renders": 0, "written": 0}
    r = renderer_for(renderer, job.scene_config)
    _, scene = sample_item_scene(job, task.index)
    base = base_settings(spec, job, scene)
    settings = {v: value_settings(spec, base, v) for v in missing}
    model = SensorModel(job.profile)
    for v, s in settings.items():
        try:
            model.check_iso(s["iso"])
            model.check_exposure_time(s["exposure_time_s"])
        except InputError as exc:
            raise InputError(f"scene {iid}, {value_dir(spec.param, v)}: {exc}") from None
    renders = 0
    groups = [[v] for v in missing] if spec.renders_per_value else [missing]
    for group in groups:
        s0 = settings[group[0]]
        changes = {"f_number": s0["f_number"], "focal_length_mm": s0["focal_length_mm"],
                   "exposure_time_s": s0["exposure_time_s"] if spec.renders_per_value
                   else base["exposure_time_s"]}
        capture = capture_item(job, task.index, r, camera_changes=changes)
        renders += 1
        for v in group:
            s = settings[v]
            record = {"mode": "sweep", "param": spec.param, "value": v, "pair": spec.pair,
                      "base": base, "rendered_exposure_time_s": changes["exposure_time_s"],
                      **{k: s[k] for k in ("iso", "exposure_time_s", "f_number")}}
            write_capture(job, capture, writers[v], iid, iso=s["iso"],
                          exposure_time_s=s["exposure_time_s"], f_number=s["f_number"],
                          sensor_key=(value_key(spec.param, v),), exposure_record=record)
    return {"id": iid, "renders": renders, "written": len(missing)}


def sweep(job: Job, spec: SweepSpec, out_dir: str | os.PathLike, scenes: int, *,
          workers: int = 1, ray_address: str | None = None, force: bool = False,
          renderer: RenderBackend | None = None, progress: bool = True) -> dict[str, Any]:
    """Run a sweep of ``scenes`` scenes into ``out_dir`` (resumable like generate)."""
    if isinstance(scenes, bool) or not isinstance(scenes, int) or scenes < 1:
        raise InputError(f"--scenes must be a positive integer, got {scenes!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers must be a positive integer, got {workers!r}")
    check_spec(spec, job)
    if ray_address is not None:
        import_ray()
    out = Path(out_dir)
    check_output_folder(out)
    base_config = job.config()
    base_config["generator"] = "synth sweep"
    writers = {}
    for v in spec.values:
        cfg = dict(base_config, sweep={**spec.to_dict(), "value": v, "values": None})
        d = out / value_dir(spec.param, v)
        check_output_folder(d)
        writers[v] = (prepare_folder(d, {"config": cfg, "seed": job.seed, "n": scenes},
                                     force=force, n=scenes), cfg)
    ids = [item_id(i) for i in range(scenes)]
    todo = [i for i, iid in enumerate(ids)
            if not all(w.is_complete(iid) for w, _ in writers.values())]
    for i in todo:
        for w, _ in writers.values():
            if not w.is_complete(ids[i]):
                w.remove_partial(ids[i])
    threads = None
    if workers > 1 or ray_address is not None:
        threads = max(1, (os.cpu_count() or 1) // max(workers, 1))
    if renderer is None and todo and workers <= 1 and ray_address is None:
        renderer = renderer_for(None, job.scene_config)
    tasks = [SweepTask(job=job, spec=spec, out_dir=str(out), index=i, threads=threads)
             for i in todo]
    report = run_tasks(make_sweep_scene, tasks, [ids[i] for i in todo], workers=workers,
                       ray_address=ray_address, renderer=renderer, progress=progress,
                       desc=f"sweep {spec.param}", renderer_factory=worker_renderer)
    result = {"out": str(out), "failed": dict(sorted(report.failed.items())),
              "renders": sum(r["renders"] for r in report.results),
              "datasets": [value_dir(spec.param, v) for v in spec.values], "complete": False}
    if report.failed:
        return result
    for w, cfg in writers.values():
        if job.library is not None:  # a library config: credit every model shown
            write_dataset_credits(w.root, (w.read_meta(i) or {} for i in ids),
                                  job.library.manifest)
        w.finalize(ids, config=cfg, seed=job.seed)
        (w.root / STATE_FILE).unlink(missing_ok=True)
    write_json(out / SWEEP_FILE, {"format": "rawsight-sweep", "format_version": 1,
                                  **spec.to_dict(), "scenes": scenes, "seed": job.seed,
                                  "datasets": result["datasets"], "config": base_config})
    result["complete"] = True
    return result
