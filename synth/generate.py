"""Dataset generation: scene sampling -> exposure -> render -> sensor -> canonical dataset.

One per-item function, :func:`make_item`, does everything for item ``i`` from a
:class:`Job` (plain, picklable data) and writes the item atomically; the orchestrator
:func:`generate_dataset` runs it in-process, in worker processes (``workers``) or as Ray
tasks (``ray_address``) with the same result, because item ``i``'s randomness comes only
from its seed: ``item_seed(seed, i)`` (numpy ``SeedSequence(seed, spawn_key=(i,))``), split
into independent streams for the scene, the exposure, the renderer and the sensor noise.

Exposure (auto mode) is chosen before the real render, because the chosen F-number and
exposure time change the render itself (depth of field, motion blur through sub-frames):
by default an incident-light reading of the scene's lighting summary (free), or with
``exposure.metering: average | centre_weighted`` a reflected-light reading of a tiny
pre-render (one more render call per item; see :mod:`synth.exposure`).
The camera's sensor size is the profile's (height from the output aspect), set in the
scene config before sampling so object placement sees the real field of view.

Resume. Items are committed by their ``meta/ID.json`` (written last); a rerun after
Ctrl-C or ``kill -9`` removes leftover temporaries and partial items, keeps committed
items untouched, makes the missing ones and then writes ``coco.json``, the splits and
``manifest.json``: the result is byte-identical to an uninterrupted run. A folder made
with a different config (or seed) is refused unless ``force``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from rawsight_format.jsonio import json_bytes, read_json, write_json
from rawsight_format.schema import ID_RE
from rawsight_format.version import rawsight_version

from .backend import RenderBackend, check_render_output
from .captures import SceneTask, dataset_ids, make_scene
from .dataset import DatasetWriter
from .errors import InputError
from .exposure import (
    ExposureRule,
    check_rule_against_profile,
    choose_exposure,
    incident_equivalent_luminance,
    meter_luminance,
    parse_exposure_config,
    scene_illuminance_lux,
)
from .photosites import (
    PASCALRAW_PHOTOSITES,
    Photosites,
    noise_profile,
    parse_photosites,
    resolve_photosites,
)
from .runner import RunReport, import_ray, run_tasks  # noqa: F401  (re-exported)
from .sensor import CameraSettings, SensorModel, SensorProfile, load_profile

__all__ = ["PASCALRAW_PHOTOSITES", "Job", "build_job", "generate_dataset", "item_id", "item_seed",
           "renderer_for", "limit_threads"]

STATE_FILE = ".rawsight-generate.json"
ID_DIGITS = 6
# Seed streams of one item.
STREAM_SCENE, STREAM_EXPOSURE, STREAM_RENDER, STREAM_SENSOR = 0, 1, 2, 3
#: Renderer stats copied into meta files: only those that are a function of the inputs
#: (wall-clock seconds and scene-cache hits would break same-seed-same-bytes).
DETERMINISTIC_STATS = ("variant", "mitsuba_version", "spp", "width", "height", "seed",
                       "radiance_unit", "subframes", "blur_px", "mitsuba_render_calls",
                       "denoised", "denoiser", "noise_floor", "nonfinite_pixels",
                       "labels_convention", "significant_bits")


def item_id(index: int) -> str:
    return f"{index:0{ID_DIGITS}d}"


def item_seed(seed: int, index: int) -> int:
    """The seed of item ``index`` of a dataset seeded ``seed`` (63 bits, order-free).

    >>> item_seed(0, 3) == item_seed(0, 3) != item_seed(0, 4)
    True
    """
    state = np.random.SeedSequence(int(seed), spawn_key=(int(index),)).generate_state(2, np.uint32)
    return int((int(state[0]) << 31) ^ int(state[1])) & ((1 << 63) - 1)


def stream(seed: int, *key: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(int(seed), spawn_key=tuple(int(k) for k in key))


def stream_rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(stream(seed, *key))


def render_seed(seed: int) -> int:
    """A 31-bit renderer seed from an item seed."""
    return int(stream(seed, STREAM_RENDER).generate_state(1, np.uint32)[0]) & 0x7FFFFFFF


# --------------------------------------------------------------------------- the job


@dataclass(frozen=True)
class Job:
    """Everything an item needs, as plain picklable data (no file reads in workers)."""

    profile: SensorProfile
    scene_config: Mapping[str, Any]
    exposure: ExposureRule
    width: int = 600
    height: int = 400
    spp: int = 64
    seed: int = 0
    photosites_averaged: str | tuple[int, int, int] = "area"
    rgb: bool = True
    config_path: str | None = None
    captures_per_scene: int = 1

    def photosites(self) -> Photosites:
        """Photosites per output site (``area``: from the profile's resolution and the size)."""
        p = self.profile
        return resolve_photosites(self.photosites_averaged, p.width, p.height,
                                  self.width, self.height)

    def config(self) -> dict[str, Any]:
        """The dataset config recorded in ``manifest.json`` (what reproduces the data)."""
        return {
            "generator": "synth generate",
            "width": self.width, "height": self.height, "spp": self.spp,
            "sensor": self.profile.summary(),
            "exposure": self.exposure.to_dict(),
            "scene_config": _plain(self.scene_config),
            "scene_config_file": self.config_path,
            "photosites_averaged": (list(self.photosites_averaged)
                                    if isinstance(self.photosites_averaged, tuple)
                                    else self.photosites_averaged),
            "photosites": self.photosites().to_dict(),
            "captures_per_scene": self.captures_per_scene,
            "rgb": self.rgb,
        }


def _plain(obj: Any) -> Any:
    """A JSON round trip (tuples -> lists), so configs compare equal after reading back."""
    import json

    return json.loads(json_bytes(obj))


def build_job(*, sensor: str = "nikon-d3200", config_path: str | os.PathLike | None = None,
              width: int = 600, height: int = 400, spp: int = 64, seed: int = 0,
              photosites_averaged: int | str | Sequence[int] = "area", rgb: bool = True,
              captures_per_scene: int = 1) -> Job:
    """Load and check everything before any file is written (bad input -> InputError)."""
    from .scene import load_scene_config, validate_config

    photosites_averaged = parse_photosites(photosites_averaged)
    k = captures_per_scene
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= 64:
        raise InputError(f"--captures-per-scene must be an integer in 1..64, got {k!r}")
    for name, v, lo, hi in (("width", width, 8, 16384), ("height", height, 8, 16384),
                            ("spp", spp, 1, 65536)):
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise InputError(f"--{name.replace('_', '-')} must be an integer in {lo}..{hi}, got {v!r}")
    if width % 2 or height % 2:
        raise InputError(f"--width and --height must be even (a Bayer mosaic), got {width}x{height}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"--seed must be a non-negative integer, got {seed!r}")
    profile = load_profile(sensor)
    cfg = load_scene_config(config_path)
    where = str(config_path) if config_path is not None else "scene config"
    rule = parse_exposure_config(cfg.get("exposure"), f"{where}: exposure")
    check_rule_against_profile(rule, profile, f"{where}: exposure")
    # The camera's sensor is the profile's: width from the profile, height from the aspect.
    cfg = copy.deepcopy(dict(cfg))
    cam = dict(cfg.get("camera", {}))
    cam["sensor_width_mm"] = round(profile.sensor_width_mm, 6)
    cam["sensor_height_mm"] = round(profile.sensor_width_mm * height / width, 6)
    cfg["camera"] = cam
    cfg = validate_config(cfg, where)
    return Job(profile=profile, scene_config=cfg, exposure=rule, width=width, height=height,
               spp=spp, seed=seed, photosites_averaged=photosites_averaged, rgb=rgb,
               config_path=None if config_path is None else os.fspath(config_path),
               captures_per_scene=captures_per_scene)


# --------------------------------------------------------------------------- one item


def software_versions(render_stats: Mapping[str, Any] | None = None) -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {"rawsight": rawsight_version(), "numpy": np.__version__}
    for pkg in ("mitsuba", "drjit"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    if render_stats and "variant" in render_stats:
        out["mitsuba_variant"] = str(render_stats["variant"])
    return out


def deterministic_stats(stats: Mapping[str, Any] | None) -> dict[str, Any]:
    """The renderer stats that are a function of the inputs (:data:`DETERMINISTIC_STATS`)."""
    if not stats:
        return {}
    out = {k: _plain(stats[k]) for k in DETERMINISTIC_STATS if k in stats}
    if isinstance(out.get("noise_floor"), dict):
        # Open Image Denoise's output differs in the last float digits between processes
        # (thread scheduling), so its measured noise is not a function of the inputs: keep
        # only the Mitsuba-only part of the noise floor.
        out["noise_floor"] = {k: v for k, v in out["noise_floor"].items()
                              if not k.startswith("denoised")}
    return out


@dataclass
class Capture:
    """One rendered scene and the exposure chosen for it."""

    index: int
    seed: int
    scene: Any
    exposure: Any
    radiance: np.ndarray
    labels: list
    stats: dict
    instances: np.ndarray | None = None  # H x W uint16 object ids (the render's)


def sample_item_scene(job: Job, index: int):
    """Item ``index``'s scene (seeded from ``item_seed(job.seed, index)``)."""
    from .scene import sample_scene

    seed = item_seed(job.seed, index)
    return seed, sample_scene(job.scene_config, stream_rng(seed, STREAM_SCENE), seed=seed)


def capture_item(job: Job, index: int, renderer: RenderBackend, *, camera_changes: Mapping[str, Any] | None = None,
                 auto_exposure: bool = True) -> Capture:
    """Sample, expose (meter a pre-render in auto mode) and render item ``index``."""
    seed, scene = sample_item_scene(job, index)
    cam = scene.camera
    rseed = render_seed(seed)
    rng_exp = stream_rng(seed, STREAM_EXPOSURE)
    choice = None
    if camera_changes:
        scene = scene.with_camera(**camera_changes)
    elif auto_exposure:
        metered = None
        if job.exposure.mode == "auto" and job.exposure.metering == "incident":
            metered = incident_equivalent_luminance(scene_illuminance_lux(scene),
                                                    job.exposure.meter_calibration_k)
        elif job.exposure.mode == "auto":  # through-the-lens: meter a tiny pre-render
            mw, _, mspp = job.exposure.metering_render
            mw = max(4, min(mw, job.width))
            mh = max(4, int(round(mw * job.height / job.width)))
            pre = renderer.render(scene, width=mw, height=mh, spp=mspp, seed=rseed)
            metered = meter_luminance(np.asarray(pre.radiance), job.exposure.metering)
        choice = choose_exposure(job.exposure, job.profile, focal_length_mm=cam.focal_length_mm,
                                 scene_f_number=cam.f_number,
                                 scene_exposure_time_s=cam.exposure_time_s, rng=rng_exp,
                                 metered_luminance_cd_m2=metered)
        if job.exposure.mode == "auto":
            details = {"metering": job.exposure.metering}
            if job.exposure.metering == "incident":
                details["incident_illuminance_lux"] = scene_illuminance_lux(scene)
            choice = dataclasses.replace(choice, details=details)
        scene = scene.with_camera(f_number=choice.f_number, exposure_time_s=choice.exposure_time_s)
    result = check_render_output(
        renderer.render(scene, width=job.width, height=job.height, spp=job.spp, seed=rseed),
        job.width, job.height, f"item {item_id(index)}: the renderer")
    radiance = np.asarray(result.radiance)
    return Capture(index=index, seed=seed, scene=scene, exposure=choice, radiance=radiance,
                   labels=list(result.labels), stats=dict(result.stats or {}),
                   instances=np.asarray(result.instances))


def camera_intrinsics(scene, width: int, height: int) -> dict[str, Any]:
    cam = scene.camera
    fpx = cam.focal_length_mm / cam.sensor_width_mm * width
    return {
        "focal_length_mm": cam.focal_length_mm,
        "sensor_width_mm": cam.sensor_width_mm,
        "sensor_height_mm": cam.sensor_height_mm,
        "focal_length_px": fpx,
        "principal_point_px": [width / 2.0, height / 2.0],
        "focus_distance_m": cam.focus_distance_m,
        "position_m": list(cam.position_m),
        "look_at_m": list(cam.look_at_m),
        "up": list(cam.up),
        "mode": getattr(cam, "mode", None),
    }


def write_capture(job: Job, capture: Capture, writer: DatasetWriter, out_id: str, *,
                  iso: float, exposure_time_s: float, f_number: float,
                  sensor_key: Sequence[int] = (), extra_meta: Mapping[str, Any] | None = None,
                  exposure_record: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Apply the sensor model (+ ISP) to a capture and write it as item ``out_id``."""
    from .isp import render_srgb8, sos_exposure_gain

    profile = job.profile
    model = SensorModel(profile)
    cam = capture.scene.camera
    settings = CameraSettings(iso=iso, exposure_time_s=exposure_time_s, f_number=f_number,
                              focal_length_mm=cam.focal_length_mm)
    rng = stream_rng(capture.seed, STREAM_SENSOR, *sensor_key)
    # Canonical datasets are RGGB: the readout window starts on a red site (for an RGGB
    # profile that is its own phase; otherwise a one-site shift of the window).
    sites = job.photosites()
    frame = model.expose(capture.radiance, settings, rng, cfa_pattern="RGGB",
                         sensor_width_mm=cam.sensor_width_mm, photosites_averaged=sites,
                         where=f"item {out_id} radiance")
    rgb = None
    isp = {"demosaic": "Malvar 2004 (colour-demosaicing)", "white_balance": "AsShotNeutral (D65)",
           "exposure_gain": sos_exposure_gain(profile.lens_transmission,
                                              job.exposure.meter_calibration_k),
           "transfer": "sRGB, clipped",
           "highlights": "white balance and clip to the rendition's white before the demosaic, "
                         "colour next to areas clipped in every channel blended to grey"}
    if job.rgb:
        rgb = render_srgb8(frame.mosaic, cfa_pattern="RGGB", black_level=frame.black_level,
                           white_level=frame.white_level, as_shot_neutral=profile.as_shot_neutral,
                           color_matrix=profile.color_matrix, exposure_gain=isp["exposure_gain"])
    sensor = profile.summary()
    sensor["readout_cfa_pattern"] = "RGGB"
    sensor["gain_dn_per_e"] = frame.gain_dn_per_e
    sensor["read_noise_e"] = model.read_noise_e(iso)
    sensor["photosites_averaged"] = list(sites.counts)
    sensor["photosites"] = sites.to_dict()
    nprof = capture_noise_profile(model, frame, exposure_time_s)
    meta = {
        "source": "synth",
        "sensor": sensor,
        "scene": capture.scene.summary(),
        "seed": capture.seed,
        "render_seed": render_seed(capture.seed),
        "camera_intrinsics": camera_intrinsics(capture.scene, job.width, job.height),
        "exposure": dict(exposure_record) if exposure_record is not None else (
            capture.exposure.to_dict() if capture.exposure is not None else {"mode": "given"}),
        "render": {"width": job.width, "height": job.height, "spp": job.spp,
                   "stats": deterministic_stats(capture.stats)},
        "raw_stats": {"saturated_fraction": frame.stats["saturated_fraction"]},
        "raw_storage": raw_storage_record(frame, profile),
        "dng": {**dng_identity(profile), "noise_profile": nprof},
        "isp": isp if job.rgb else None,
        "software": software_versions(capture.stats),
    }
    if extra_meta:
        meta.update(extra_meta)
    return writer.write_item(out_id, mosaic=frame.mosaic, cfa_pattern="RGGB",
                             black_level=frame.black_level, white_level=frame.white_level,
                             camera=settings.to_dict(), objects=capture.labels, meta=meta,
                             rgb=rgb, instances=capture.instances,
                             **dng_identity(profile), noise_profile=nprof,
                             color_matrix=profile.color_matrix,
                             as_shot_neutral=profile.as_shot_neutral)


#: DNG Make of every synthetic file: the simulator, so that LibRaw applies no camera table.
DNG_MAKE = "rawsight"


def dng_model(profile: SensorProfile) -> str:
    """DNG Model of a synthetic file: ``rawsight synth PROFILE``."""
    return f"rawsight synth {profile.name}"


def emulated_camera(profile: SensorProfile) -> str:
    """The emulated camera (DNG UniqueCameraModel), e.g. ``NIKON CORPORATION NIKON D3200``."""
    return f"{profile.make} {profile.model}"


def dng_identity(profile: SensorProfile) -> dict[str, str]:
    """Make, Model and UniqueCameraModel of every synthetic DNG (generate and flatfield)."""
    return {"make": DNG_MAKE, "model": dng_model(profile),
            "unique_camera_model": emulated_camera(profile)}


def capture_noise_profile(model: SensorModel, frame, exposure_time_s: float) -> list[float]:
    """The DNG NoiseProfile of a :class:`synth.sensor.RawFrame` from the model at its ISO.

    Temporal noise per photosite: read noise (pre and post amplifier) and dark shot noise;
    row noise enters per site with the rows its photosites span (generate and flatfield).
    """
    profile = model.profile
    sites = frame.photosites
    temporal_e = math.sqrt(model.read_noise_e(frame.iso, include_row=False) ** 2
                           + profile.dark_current_e_per_s * exposure_time_s)
    return noise_profile(gain_dn_per_e=frame.gain_dn_per_e, temporal_noise_e=temporal_e,
                         counts=sites.counts, black_dn=frame.black_level / frame.dn_scale,
                         white_dn=frame.white_level / frame.dn_scale, dn_scale=frame.dn_scale,
                         row_noise_e=profile.row_noise_e, rows=sites.rows)


def raw_storage_record(frame, profile: SensorProfile) -> dict[str, Any]:
    """How stored values relate to DN: ``value = DN * dn_scale`` (black and white too)."""
    return {"dn_scale": frame.dn_scale, "black_level": frame.black_level,
            "white_level": frame.white_level, "black_level_dn": frame.black_level / frame.dn_scale,
            "white_level_dn": frame.white_level / frame.dn_scale, "adc_bits": profile.adc_bits,
            "units": "stored value = mean DN of the averaged photosites x dn_scale, rounded"}


def renderer_for(renderer: RenderBackend | None = None,
              scene_config: Mapping[str, Any] | None = None) -> RenderBackend:
    """The given renderer, or a new Mitsuba one set up from the scene config's render
    section."""
    if renderer is not None:
        return renderer
    from .render import Renderer

    return Renderer.from_config(scene_config or {})


def limit_threads(threads: int | None) -> None:
    """Give each worker its share of the cores (Dr.Jit otherwise uses all of them)."""
    if not threads:
        return
    try:
        import drjit

        drjit.set_thread_count(int(threads))
    except Exception:  # no Dr.Jit (tests with a fake renderer): nothing to limit
        pass


# --------------------------------------------------------------------------- the folder


def _same(a: Any, b: Any) -> bool:
    return json_bytes(a) == json_bytes(b)


def check_output_folder(out: Path) -> None:
    """The folder exists (created) and is writable; else InputError (nothing written)."""
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out}: cannot create the output folder ({exc.strerror or exc})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"{out}: the output folder is not writable")


def prepare_folder(out: Path, state: Mapping[str, Any], *, force: bool, n: int,
                   ids: Sequence[str] | None = None) -> DatasetWriter:
    """Check an existing folder against ``state`` (config + seed), clean it, write the state."""
    writer = DatasetWriter(out)
    manifest_path, state_path = out / "manifest.json", out / STATE_FILE
    previous = None
    for path in (state_path, manifest_path):
        if path.is_file():
            try:
                previous = read_json(path, "dataset state")
            except InputError:
                previous = None
            if not isinstance(previous, dict):
                previous = {"config": "unreadable"}
            break
    compatible = (previous is not None and _same(previous.get("config"), state["config"])
                  and previous.get("seed") == state["seed"])
    if not compatible:
        ours = ("raw", "rgb", "annotations", "meta", "splits", "coco.json")
        has_content = previous is not None or any((out / d).exists() for d in ours)
        others = [p.name for p in out.iterdir()
                  if p.name not in (*ours, "manifest.json", STATE_FILE) and not p.name.startswith(".")]
        if (has_content or others) and not force:
            if previous is not None:
                raise InputError(f"{out}: holds a dataset made with a different config or seed; "
                                 "use another folder, the same settings, or --force to replace it")
            raise InputError(f"{out}: the folder is not empty and holds no rawsight dataset; "
                             "choose an empty folder or pass --force")
        if force:
            writer.remove_all()
            state_path.unlink(missing_ok=True)
    # Items outside the requested ids: committed ones are refused (unless --force),
    # uncommitted leftovers removed, so the folder ends up as a fresh run would make it.
    wanted = set(ids) if ids is not None else {item_id(i) for i in range(n)}
    stray = set()
    for sub, ext in (("raw", ".dng"), ("rgb", ".png"), ("annotations", ".xml"), ("meta", ".json")):
        if (out / sub).is_dir():
            stray |= {p.name[: -len(ext)] for p in (out / sub).iterdir()
                      if p.name.endswith(ext) and not p.name.startswith(".")}
    stray = sorted(i for i in stray - wanted if ID_RE.fullmatch(i) and set(i) != {"."})
    committed = [i for i in stray if writer.is_complete(i)]
    if committed and not force:
        raise InputError(f"{out}: holds {len(committed)} item(s) beyond --n {n} (e.g. "
                         f"{committed[-1]}); ask for a larger --n or pass --force")
    for i in stray:
        writer.remove_partial(i)
    writer.clean_temporaries()
    try:
        write_json(state_path, dict(state))
    except OSError as exc:
        raise InputError(f"{out}: cannot write to the output folder ({exc.strerror or exc})") from None
    return writer


def generate_dataset(job: Job, out_dir: str | os.PathLike, n: int, *, workers: int = 1,
                     ray_address: str | None = None, force: bool = False,
                     renderer: RenderBackend | None = None, progress: bool = True) -> dict[str, Any]:
    """Generate (or finish) a canonical dataset of ``n`` scenes in ``out_dir``.

    Each scene is rendered once and gives ``job.captures_per_scene`` items
    (:mod:`synth.captures`: ids, seeds, exposure per capture, splits by scene).

    Returns a report: ``made``, ``kept`` (already complete), ``failed`` ({id: reason}),
    ``manifest`` (None when items failed: rerun to retry them).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"--n must be a positive integer, got {n!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers must be a positive integer, got {workers!r}")
    if ray_address is not None:
        import_ray()
    out = Path(out_dir)
    check_output_folder(out)
    config = job.config()
    k = job.captures_per_scene
    entries = dataset_ids(n, k)
    ids = [e[0] for e in entries]
    writer = prepare_folder(out, {"config": config, "seed": job.seed, "n": n}, force=force, n=n,
                            ids=ids)
    missing: dict[int, list[int]] = {}
    kept = []
    for cid, i, j in entries:
        if writer.is_complete(cid):
            kept.append(cid)
        else:
            writer.remove_partial(cid)
            missing.setdefault(i, []).append(j)
    threads = None
    if workers > 1 or ray_address is not None:
        threads = max(1, (os.cpu_count() or 1) // max(workers, 1))
    tasks = [SceneTask(job=job, out_dir=str(out), index=i, captures=tuple(js), threads=threads)
             for i, js in sorted(missing.items())]
    if renderer is None and tasks and workers <= 1 and ray_address is None:
        renderer = renderer_for(None, job.scene_config)  # one renderer for all in-process items
    report = run_tasks(make_scene, tasks, [item_id(t.index) for t in tasks], workers=workers,
                       ray_address=ray_address, renderer=renderer, progress=progress,
                       desc="generate")
    made = sorted(c for r in report.results for c in r["ids"])
    result = {"out": str(out), "made": made, "kept": kept,
              "failed": dict(sorted(report.failed.items())), "manifest": None,
              "timings": report.results}
    if report.failed:
        return result
    result["manifest"] = writer.finalize(ids, config=config, seed=job.seed,
                                         groups=[item_id(e[1]) for e in entries])
    (out / STATE_FILE).unlink(missing_ok=True)
    return result
