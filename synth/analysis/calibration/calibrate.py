"""``synth calibrate``: a sensor profile from ordinary raw photos (:func:`calibrate`)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ...errors import InputError
from ...sensor.profiles import SENSORS_DIR, load_profile
from .frames import apply_synth_meta
from .grouping import pair_frames
from .profile_out import build_profile, profile_name, write_profile
from .rawfile import RawImage, read_raw_image
from .sensorfit import fit_sensor, iso_noise_curves

#: The stand-in base profile when no ``--base`` is given (its copied fields become assumptions).
DEFAULT_BASE = "nikon-d3200"


def read_images(paths: Sequence[str | os.PathLike], report: Callable[[str], None]
                ) -> list[RawImage]:
    """Read every file; a file that cannot be read is reported (one sentence) and skipped.
    A synth dataset's DNG takes its photosite counts and render from its meta file
    (:func:`synth.analysis.calibration.frames.apply_synth_meta`)."""
    images = []
    for path in paths:
        try:
            image = read_raw_image(path)
        except InputError as exc:
            report(f"skipped: {exc}")
            continue
        problem = apply_synth_meta(image)
        if problem:
            report(problem)
        images.append(image)
    return images


def calibrate(paths: Sequence[str | os.PathLike], out: str | os.PathLike, *,
              base: str | None = None, name: str | None = None, block: int = 8,
              paired: bool = False, pairs_file: str | os.PathLike | None = None,
              report: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """Estimate the noise of ``paths`` and write a sensor profile to ``out``.

    ``paired``: frames of one static scene at one level are paired and each frame's noise
    is what it does not share with its partner (``--paired``; which frames pair:
    :mod:`synth.analysis.calibration.grouping`). ``pairs_file``: the groups by hand
    (``--pairs``; implies ``paired``).

    Returns a summary: per-ISO curves (``S``, ``O`` per channel with blocks and residual),
    the fitted values, the problems met and, when paired, ``pairing`` (the groups, which
    file paired with which, the files taken alone and why). Raises :class:`InputError` when no file can be
    read or no ISO has enough smooth area.
    """
    if not paths:
        raise InputError("give at least one raw file")
    base_profile = load_profile(base or DEFAULT_BASE)
    images = read_images(paths, report)
    if not images:
        raise InputError("none of the raw files could be read")
    paired = paired or pairs_file is not None
    pairing = pair_frames(images, pairs_file, given=paths) if paired else None
    curves, problems = iso_noise_curves(images, block=block, paired=paired,
                                        partners=pairing.pairs if pairing else None)
    problems = (pairing.problems if pairing else []) + problems
    for problem in problems:
        report(problem)
    curves = {iso: c for iso, c in curves.items() if c.curves}
    if not curves:
        names = ", ".join(os.path.basename(im.path) for im in images[:3])
        more = f" and {len(images) - 3} more" if len(images) > 3 else ""
        raise InputError(f"no ISO had enough smooth area to estimate the noise in {names}{more} "
                         f"({len(images)} files read)")
    fits = fit_sensor(curves, base_profile)
    used = [im for im in images if any(im.path in c.files for c in curves.values())]
    data = build_profile(used, curves, fits, base_profile.path or str(SENSORS_DIR / f"{DEFAULT_BASE}.yaml"),
                         explicit_base=base is not None, name=name or profile_name(out))
    write_profile(out, data)
    return {"profile": str(Path(out)), "files_read": len(images), "files_used": len(used),
            "iso": {f"{k:g}": v.to_dict() for k, v in curves.items()},
            "fits": {k: {"value": v.value, "files": v.files, "residual": v.residual}
                     for k, v in fits.items()},
            "problems": problems, **({"pairing": pairing.to_dict()} if pairing else {})}
