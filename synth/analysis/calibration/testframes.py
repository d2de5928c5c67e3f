"""Frames of known noise for checking ``synth calibrate`` and ``synth compare``.

The sensor model itself (:meth:`synth.sensor.model.SensorModel.photons_to_raw`, single
photosites, no renderer) exposes a smooth synthetic photon field: a log ramp of levels
from deep shadow (1e-4 of saturation, with a black floor) to beyond white, bent by a slow
vertical wave, so every level has smooth area. Each DNG carries the model's NoiseProfile
(tag 51041, :meth:`synth.sensor.model.SensorModel.noise_profile`) and ``synth generate``'s
identity, so the truth of every frame travels with it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ...sensor.model import SensorModel
from ...sensor.profiles import SensorProfile

EXPOSURE_TIME_S = 0.01


def smooth_field(height: int, width: int, *, brightness: float = 1.0, top: float = 1.2
                 ) -> np.ndarray:
    """``H x W`` relative level in ``[1e-4, top] x brightness`` (1 = green saturation)."""
    y, x = np.mgrid[0:height, 0:width] / max(height, width)
    u = np.clip(-0.2 + 1.2 * (0.75 * x + 0.25 * (0.5 + 0.5 * np.sin(2 * np.pi * 0.7 * y))), 0, None)
    return brightness * 10.0 ** (-4.0 + (4.0 + np.log10(top)) * u)


def expose_field(model: SensorModel, iso: float, level: np.ndarray, rng: np.random.Generator,
                 *, black_level: int | None = None):
    """A :class:`synth.sensor.model.RawFrame` of a grey field (level 1 = green saturation)."""
    qe = np.asarray(model.profile.colour_response)
    grey = level * model.saturation_e(iso) / float(qe[1].sum())
    photons = np.repeat(grey[..., None], 3, axis=2)
    return model.photons_to_raw(photons, iso, EXPOSURE_TIME_S, rng, black_level=black_level)


def write_smooth_frames(out_dir: str | os.PathLike, profile: SensorProfile, isos: Sequence[float],
                        *, frames_per_iso: int = 1, size: tuple[int, int] = (384, 512),
                        seed: int = 0) -> list[Path]:
    """Write ``frames_per_iso`` DNGs per ISO (``size`` = height, width); returns the paths."""
    return write_field_frames(Path(out_dir), profile, isos, smooth_field(*size),
                              np.random.default_rng(seed), frames_per_iso, "iso{iso:05d}_{k}")


def write_field_frames(out_dir: Path, profile: SensorProfile, isos: Sequence[float],
                       level: np.ndarray, rng: np.random.Generator, frames_per_iso: int,
                       name: str) -> list[Path]:
    """``frames_per_iso`` DNGs per ISO of one grey ``level`` field (:func:`expose_field`),
    each with the model's NoiseProfile, named ``name.format(iso=ISO, k=K) + ".dng"``."""
    from ...sensor.dng import dng_identity, write_dng

    model = SensorModel(profile)
    paths = []
    for iso in isos:
        for k in range(frames_per_iso):
            frame = expose_field(model, iso, level, rng)
            path = out_dir / (name.format(iso=int(iso), k=k) + ".dng")
            write_dng(path, frame.mosaic, cfa_pattern=frame.cfa_pattern,
                      black_level=frame.black_level, white_level=frame.white_level, iso=iso,
                      exposure_time_s=EXPOSURE_TIME_S, f_number=5.6, focal_length_mm=35.0,
                      color_matrix=profile.color_matrix, as_shot_neutral=profile.as_shot_neutral,
                      noise_profile=model.noise_profile(frame, EXPOSURE_TIME_S),
                      **dng_identity(profile))
            paths.append(path)
    return paths


def textured_field(height: int, width: int, scene_seed: int, *, texture: float = 0.08
                   ) -> np.ndarray:
    """:func:`smooth_field` times a fixed fine texture ``1 + a N(0, 1)`` per pixel whose
    contrast ``a`` falls from ``texture`` in the shadows (the ramp's left) to a fifth of it
    in the highlights (textured ground, smoother sky): its share of a block's variance is
    no ``P x^2``, so the frame-by-frame fit cannot take it out. ``scene_seed`` draws the
    texture, and an odd one turns the frame by 180 degrees: another scene at the same
    brightness."""
    rng = np.random.default_rng([scene_seed, height, width])
    x = np.arange(width)[None, :] / width
    contrast = texture * (1.0 - 0.8 * x)
    field = smooth_field(height, width) * np.clip(
        1.0 + contrast * rng.standard_normal((height, width)), 0.0, None)
    return field[::-1, ::-1] if scene_seed % 2 else field


def write_textured_frames(out_dir: str | os.PathLike, profile: SensorProfile,
                          isos: Sequence[float], *, frames_per_iso: int = 3,
                          size: tuple[int, int] = (256, 384), scene_seed: int = 0,
                          texture: float = 0.08, seed: int = 0, prefix: str = "shot"
                          ) -> list[Path]:
    """Plain DNGs (no meta file) of one static textured scene (:func:`textured_field`):
    ``frames_per_iso`` frames per ISO at the same settings, independent temporal noise
    (``seed``), as a photographer on a tripod shoots them for ``synth calibrate --paired``.
    Each carries the model's NoiseProfile; returns the paths (``PREFIX_ISO_K.dng``)."""
    level = textured_field(*size, scene_seed, texture=texture)
    return write_field_frames(Path(out_dir), profile, isos, level,
                              np.random.default_rng([seed, scene_seed]), frames_per_iso,
                              prefix + "_iso{iso:05d}_{k}")


def write_smooth_dataset(root: str | os.PathLike, profile: SensorProfile, *, items: int = 6,
                         isos: Sequence[float] = (400, 1600), brightness: float = 1.0,
                         size: tuple[int, int] = (192, 256), black_level: int = 64,
                         seed: int = 0) -> Path:
    """A small canonical dataset of smooth frames (for ``synth compare`` tests and docs).

    Camera settings and object boxes come from ``seed`` alone, so two datasets that differ
    only in ``brightness`` (the scene's light, exposed by the same sensor) share them; the
    ``black_level`` pedestal keeps the dark noise off the ADC floor.
    """
    from ...dataset.writer import DatasetWriter
    from ...sensor.dng import dng_identity

    model = SensorModel(profile)
    layout = np.random.default_rng(seed)
    noise = np.random.default_rng([seed, round(brightness * 1000)])
    writer = DatasetWriter(root)
    height, width = size
    level = smooth_field(height, width, brightness=brightness, top=0.5)
    ids = []
    for index in range(items):
        iso = float(isos[index % len(isos)])
        camera = {"iso": iso, "exposure_time_s": float(layout.choice([1 / 500, 1 / 125, 1 / 30])),
                  "f_number": float(layout.choice([4.0, 5.6, 8.0])),
                  "focal_length_mm": float(layout.uniform(18, 55))}
        objects = []
        for _ in range(int(layout.integers(1, 4))):
            w, h = (float(v) for v in layout.uniform(8, 80, size=2))
            x1, y1 = float(layout.uniform(0, width - w)), float(layout.uniform(0, height - h))
            objects.append({"class": str(layout.choice(["car", "person", "bicycle"])),
                            "box": [x1, y1, x1 + w, y1 + h], "truncated": False,
                            "occluded": False, "difficult": False})
        frame = expose_field(model, iso, level, noise, black_level=black_level)
        item_id = f"{index:06d}"
        writer.write_item(item_id, mosaic=frame.mosaic, cfa_pattern=frame.cfa_pattern,
                          black_level=frame.black_level, white_level=frame.white_level,
                          camera=camera, objects=objects,
                          meta={"source": "synth", "sensor": {"name": profile.name},
                                "brightness": brightness},
                          color_matrix=profile.color_matrix, as_shot_neutral=profile.as_shot_neutral,
                          noise_profile=model.noise_profile(frame, EXPOSURE_TIME_S),
                          **dng_identity(profile))
        ids.append(item_id)
    writer.finalize(ids, config={"generator": "synth.analysis.calibration.testframes",
                                 "brightness": brightness}, seed=seed)
    return Path(root)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m synth.analysis.calibration.testframes OUT``: the test fixtures of the README.

    ``OUT/a`` and the 1.6 x brighter ``OUT/b`` (``synth compare``, docs/compare-example.png)
    and ``OUT/frames``: one 384 x 512 D3200 frame per ISO 100-6400 (``synth calibrate``).
    """
    import argparse

    from ...sensor.profiles import load_profile

    ap = argparse.ArgumentParser(description=main.__doc__.split("\n")[0])
    ap.add_argument("out", type=Path)
    args = ap.parse_args(argv)
    profile = load_profile("nikon-d3200")
    write_smooth_dataset(args.out / "a", profile, seed=5)
    write_smooth_dataset(args.out / "b", profile, seed=5, brightness=1.6)
    write_smooth_frames(args.out / "frames", profile, (100, 200, 400, 800, 1600, 3200, 6400),
                        seed=3)
    print(f"wrote {args.out / 'a'}, {args.out / 'b'} and {args.out / 'frames'}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
