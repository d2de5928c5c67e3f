"""One dataset item: scene sampling -> exposure -> render -> sensor -> a canonical item.

Everything item ``i`` needs is a :class:`Job` (plain, picklable data, checked by
:func:`build_job` before anything is written). :func:`capture_item` samples, exposes and
renders scene ``i``; :func:`write_capture` applies the sensor model (and the ISP) to the
render and writes one item atomically. The dataset run (:mod:`synth.dataset.generate`, through
:mod:`synth.dataset.captures`) calls them in-process, in worker processes or as Ray tasks with
the same result, because item ``i``'s randomness comes only from its seed: ``item_seed(seed,
i)`` (numpy ``SeedSequence(seed, spawn_key=(i,))``), split into independent streams for the
scene, the exposure, the renderer and the sensor noise.

Exposure (auto mode) is chosen before the real render, because the chosen F-number and
exposure time change the render itself (depth of field, motion blur through sub-frames):
by default an incident-light reading of the scene's lighting summary (free), or with
``exposure.metering: average | centre_weighted`` a reflected-light reading of a tiny
pre-render (one more render call per item; see :mod:`synth.sensor.exposure`).
The camera's sensor size is the profile's (height from the output aspect), set in the
scene config before sampling so object placement sees the real field of view; with
``scene_sensor`` (``--scene-sensor``) the scenes are sampled for that profile's sensor and
the job's profile takes them at the same field of view (:mod:`synth.dataset.subset`).
"""

from __future__ import annotations

import copy
import dataclasses
import os
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from rawsight_format.jsonio import json_bytes
from rawsight_format.version import rawsight_version

from ..errors import InputError
from ..library.scenes import SceneLibrary, scene_library
from ..render.backend import RenderBackend, check_render_output
from ..scene import Scene, load_scene_config, sample_scene, validate_config
from ..sensor.dng import dng_identity
from ..sensor.exposure import (
    ExposureChoice,
    ExposureRule,
    check_rule_against_profile,
    choose_exposure,
    incident_equivalent_luminance,
    meter_luminance,
    parse_exposure_config,
    scene_illuminance_lux,
)
from ..sensor.model import CameraSettings, RawFrame, SensorModel, SensorProfile, load_profile
from ..sensor.photosites import Photosites, parse_photosites, resolve_photosites
from .scene_camera import SceneCamera
from .writer import DatasetWriter

__all__ = ["Capture", "Job", "build_job", "capture_item", "write_capture", "item_id",
           "item_seed", "renderer_for", "limit_threads", "worker_renderer"]

ID_DIGITS = 6
# Seed streams of one item.
STREAM_SCENE, STREAM_EXPOSURE, STREAM_RENDER, STREAM_SENSOR = 0, 1, 2, 3
#: Renderer stats copied into meta files: only those that are a function of the inputs
#: (wall-clock seconds and scene-cache hits would break same-seed-same-bytes).
DETERMINISTIC_STATS = ("variant", "mitsuba_version", "spp", "width", "height", "seed",
                       "radiance_unit", "subframes", "blur_px", "mitsuba_render_calls",
                       "denoised", "denoiser", "noise_floor", "nonfinite_pixels",
                       "labels_convention", "significant_bits", "rr_depth", "max_depth",
                       "sampler", "llvm_target")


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
    #: The asset library's models when the scene config asks for them (else None); not
    #: part of :meth:`config` (the scene config's ``assets`` section says what was asked).
    library: SceneLibrary | None = None
    #: ``--scene-sensor``: scenes sampled for another sensor, captured by ``profile`` at
    #: the same field of view (:class:`synth.dataset.scene_camera.SceneCamera`); None: the
    #: scenes are sampled for ``profile``'s own sensor.
    scene_camera: SceneCamera | None = None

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
            # only when set, so configs without it (every dataset before it) are unchanged
            **({"scene_camera": self.scene_camera.to_dict()} if self.scene_camera else {}),
        }


def _plain(obj: Any) -> Any:
    """A JSON round trip (tuples -> lists), so configs compare equal after reading back."""
    import json

    return json.loads(json_bytes(obj))


def build_job(*, sensor: str = "nikon-d3200", config_path: str | os.PathLike | None = None,
              width: int = 600, height: int = 400, spp: int = 64, seed: int = 0,
              photosites_averaged: int | str | Sequence[int] = "area", rgb: bool = True,
              captures_per_scene: int = 1, scene_sensor: str | None = None) -> Job:
    """Load and check everything before any file is written (bad input -> InputError).

    ``scene_sensor``: a profile name or path; sample the scenes for its sensor and capture
    them with ``sensor`` at the same field of view (:class:`SceneCamera`)."""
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
    # The camera's sensor is the profile's (or --scene-sensor's, for sampling): width from
    # the profile, height from the aspect.
    sampled_for = profile if scene_sensor is None else load_profile(scene_sensor)
    cfg = copy.deepcopy(dict(cfg))
    cam = dict(cfg.get("camera", {}))
    cam["sensor_width_mm"] = round(sampled_for.sensor_width_mm, 6)
    cam["sensor_height_mm"] = round(sampled_for.sensor_width_mm * height / width, 6)
    cfg["camera"] = cam
    scene_camera = None
    if scene_sensor is not None:
        scene_camera = SceneCamera(
            sampled_profile=sampled_for.name, sampled_sensor_width_mm=cam["sensor_width_mm"],
            sampled_sensor_height_mm=cam["sensor_height_mm"],
            sensor_width_mm=round(profile.sensor_width_mm, 6),
            sensor_height_mm=round(profile.sensor_width_mm * height / width, 6))
    cfg = validate_config(cfg, where)
    library = scene_library(cfg, where)  # refuses library configs without the library
    return Job(library=library, profile=profile, scene_config=cfg, exposure=rule, width=width, height=height,
               spp=spp, seed=seed, photosites_averaged=photosites_averaged, rgb=rgb,
               config_path=None if config_path is None else os.fspath(config_path),
               captures_per_scene=captures_per_scene, scene_camera=scene_camera)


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
    scene: Scene
    exposure: ExposureChoice | None  # None: the camera was given (``camera_changes``)
    radiance: np.ndarray
    labels: list
    stats: dict
    instances: np.ndarray | None = None  # H x W uint16 object ids (the render's)


def sample_item_scene(job: Job, index: int) -> tuple[int, Scene]:
    """Item ``index``'s seed and scene (seeded from ``item_seed(job.seed, index)``), as
    the job's camera sees it (``job.scene_camera``: the same field of view)."""
    seed = item_seed(job.seed, index)
    scene = sample_scene(job.scene_config, stream_rng(seed, STREAM_SCENE), seed=seed,
                         library=job.library)
    return seed, scene if job.scene_camera is None else job.scene_camera.capture(scene)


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


def camera_intrinsics(scene: Scene, width: int, height: int) -> dict[str, Any]:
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
                  exposure_record: Mapping[str, Any] | None = None,
                  model: SensorModel | None = None,
                  software: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Apply the sensor model (+ ISP) to a capture and write it as item ``out_id``.

    ``model`` (a :class:`SensorModel` of ``job.profile``) and ``software``
    (:func:`software_versions` of ``capture.stats``): shared by the captures of one scene
    (:func:`synth.dataset.captures.write_scene_captures`), made here when not given.
    """
    from ..sensor.isp import render_srgb8, sos_exposure_gain

    profile = job.profile
    if model is None:
        model = SensorModel(profile)
    elif model.profile != profile:
        raise InputError(f"item {out_id}: the sensor model is not the job's profile")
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
    nprof = model.noise_profile(frame, exposure_time_s)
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
        "software": dict(software) if software is not None
        else software_versions(capture.stats),
    }
    if extra_meta:
        meta.update(extra_meta)
    return writer.write_item(out_id, mosaic=frame.mosaic, cfa_pattern="RGGB",
                             black_level=frame.black_level, white_level=frame.white_level,
                             camera=settings.to_dict(),
                             objects=labels_with_asset_ids(capture.labels, capture.scene),
                             meta=meta,
                             rgb=rgb, instances=capture.instances,
                             **dng_identity(profile), noise_profile=nprof,
                             color_matrix=profile.color_matrix,
                             as_shot_neutral=profile.as_shot_neutral)


def labels_with_asset_ids(labels: Sequence[Mapping[str, Any]], scene: Scene) -> list[dict]:
    """The renderer's labels, each library object's with its ``asset_id`` added."""
    ids = {o.id: str(o.params["asset_id"]) for o in scene.objects if o.asset == "library"}
    return [dict(lab, asset_id=ids[lab["id"]]) if lab.get("id") in ids else dict(lab)
            for lab in labels]


def raw_storage_record(frame: RawFrame, profile: SensorProfile) -> dict[str, Any]:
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
    from ..render.renderer import Renderer

    return Renderer.from_config(scene_config or {})


def worker_renderer(task) -> RenderBackend:
    """The renderer a worker process makes for a batch of tasks (``task.threads`` Dr.Jit
    threads; :func:`synth.dataset.runner.run_batch`)."""
    limit_threads(task.threads)
    return renderer_for(None, task.job.scene_config)


def limit_threads(threads: int | None) -> None:
    """Give each worker its share of the cores (Dr.Jit otherwise uses all of them)."""
    if not threads:
        return
    try:
        import drjit

        drjit.set_thread_count(int(threads))
    except Exception:  # no Dr.Jit (tests with a fake renderer): nothing to limit
        pass
