"""EMVA 1288 photon-transfer measurement, simulated (``synth flatfield``).

:func:`write_flatfield` drives :meth:`synth.sensor.model.SensorModel.photons_to_raw` with
uniform illumination of the sensor (no lens, as EMVA 1288 measures): a pair of dark
frames, and for each of ``levels`` illumination levels from dark to beyond saturation two
frames, all as DNG, plus ``flatfield.json``. The light is a uniform 500-600 nm (green band)
field: ``photons_mean`` is the mean number of green-band photons per pixel at the sensor
over the exposure. Levels are spaced linearly up to 90 % of the nominal saturation and
densely around it (the saturation point is where the temporal variance peaks).

A black level of 0 (the D3200's) would clip half of the dark noise; EMVA 1288 needs an
offset, so ``pedestal`` DN (default: enough to hold 5 sigma of the dark noise) is added and
recorded as the frames' black level.

``photosites`` (``--photosites-averaged``, as ``synth generate`` takes it; default
``single``): every site of the frames is the mean of that many digitised same-colour
photosites (:mod:`synth.sensor.photosites`); ``area`` treats the frame as the whole sensor imaged at
its ``size`` (``--size 300x200`` gives the 300 x 200 benchmark's (100, 201, 100)). Averaged
frames are stored like ``generate``'s (``dn_scale = 2^(16 - adc_bits)`` stored units per DN,
black and white scaled too); the analysis works in DN. The photon-transfer slope of an
``n``-photosite mean is the photosite's gain / ``n``. Every frame is a DNG of the same
identity as ``generate``'s (Make ``rawsight``, Model ``rawsight synth PROFILE``,
UniqueCameraModel the emulated camera) and carries its NoiseProfile (tag 51041).

:func:`analyse_flatfield` reads the frames back through rawpy/LibRaw and computes, on the
green sites, the EMVA 1288 quantities: mean ``mu_y`` and temporal variance
``sigma_y^2 = var(A - B) / 2`` of each pair, the system gain ``K`` (DN/e-) as the slope
of ``sigma_y^2 - sigma_y.dark^2`` against ``mu_y - mu_y.dark`` over 0-70 % of saturation,
the temporal dark noise ``sigma_d = sqrt(sigma_y.dark^2 - 1/12) / K`` (electrons,
quantisation noise removed), the saturation capacity ``(mu_y.sat - mu_y.dark) / K``
(electrons; ``mu_y.sat`` is the mean where the variance peaks, EMVA's definition, which
sits a little below the clip because noisy pixels start clipping early), the clip plateau
(the brightest level, where every pixel is clipped) in electrons, and the quantum
efficiency. With ``n`` photosites per site the slope is the *site's* gain ``K / n``
(``gain_dn_per_e``); the photosite's gain ``n`` times it (``photosite_gain_dn_per_e``)
gives the per-photosite quantities (read noise with the quantisation ``1/(12 n)`` plus the
storage step ``1/(12 dn_scale^2)`` removed, saturation, QE). The measured noise is also
expressed as the DNG NoiseProfile's ``variance = S x + O`` (``x`` normalised to the white
level: ``S = slope / (W - B)``, ``O = sigma_y.dark^2 / (W - B)^2``) beside the tag the
frames carry (``noise_profile``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import InputError
from .model import (
    CHANNEL_INDEX,
    QUANTISATION_VARIANCE_DN2,
    SensorModel,
    SensorProfile,
    cfa_channels,
)

FLATFIELD_FORMAT = "rawsight-flatfield"
LINEAR_RANGE = 0.7


def level_fractions(levels: int) -> np.ndarray:
    """Illumination levels as fractions of the nominal saturation photon count.

    Two thirds linear from 0 (dark) to 0.9, the rest from 0.95 to 1.03 in even steps,
    the last well beyond saturation (1.3).

    >>> level_fractions(8).round(2).tolist()
    [0.0, 0.22, 0.45, 0.68, 0.9, 0.95, 1.03, 1.3]
    """
    if levels < 8:
        raise InputError(f"--levels must be at least 8, got {levels}")
    n_sat = max(3, levels // 3)
    n_lin = levels - n_sat
    lin = np.linspace(0.0, 0.9, n_lin)
    near = np.linspace(0.95, 1.03, n_sat - 1)
    return np.concatenate([lin, near, [1.3]])


def default_pedestal(model: SensorModel, iso: float, exposure_time_s: float) -> int:
    """DN to add above the profile's black level so that 5 sigma of dark noise fits."""
    need = math.ceil(5.0 * model.dark_noise_dn(iso, exposure_time_s))
    return max(0, need - model.profile.black_level_dn)


def write_flatfield(profile: SensorProfile, iso: float, out_dir: str | os.PathLike, *,
                    levels: int = 24, size: tuple[int, int] = (256, 256),
                    pedestal: int | None = None, exposure_time_s: float = 0.01,
                    seed: int = 0, progress: bool = True,
                    photosites: Any = "single") -> dict[str, Any]:
    """Simulate the EMVA 1288 frames of ``profile`` at ``iso`` into ``out_dir``.

    ``size`` is ``(height, width)`` (even). ``photosites``: a ``--photosites-averaged``
    value (``single``, ``N``, ``R,G,B``, ``pascalraw`` or ``area``). Returns the
    ``flatfield.json`` content.
    """
    from rawsight_format.progress import progress_bar

    from rawsight_format.jsonio import write_json

    from .dng import dng_identity, write_dng
    from .photosites import parse_photosites, resolve_photosites

    model = SensorModel(profile)
    iso = model.check_iso(iso)
    model.check_exposure_time(exposure_time_s)
    h, w = size
    if h < 2 or w < 2 or h % 2 or w % 2:
        raise InputError(f"--size must be even WIDTHxHEIGHT, got {w}x{h}")
    ped = default_pedestal(model, iso, exposure_time_s) if pedestal is None else pedestal
    if isinstance(ped, bool) or not isinstance(ped, (int, np.integer)) or ped < 0:
        raise InputError(f"--pedestal must be a non-negative integer number of DN, got {ped!r}")
    black = profile.black_level_dn + int(ped)
    if black >= profile.white_level_dn // 2:
        raise InputError(f"pedestal {ped} DN leaves too little range below the white level "
                         f"{profile.white_level_dn}")
    sites = resolve_photosites(parse_photosites(photosites), profile.width, profile.height, w, h)
    fractions = level_fractions(levels)
    qe = np.asarray(profile.colour_response)
    qe_green = float(qe[CHANNEL_INDEX["G"], CHANNEL_INDEX["G"]])
    sat_e = model.saturation_e(iso, black)
    sat_photons = sat_e / qe_green
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    f_number, focal = profile.lens_f_number_min[0], profile.lens_focal_length_mm[0]

    def frame(photons_mean: float, key: tuple[int, int], rel: str) -> str:
        photons = np.zeros((h, w, 3))
        photons[..., CHANNEL_INDEX["G"]] = photons_mean
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
        raw = model.photons_to_raw(photons, iso, exposure_time_s, rng, black_level=black,
                                   photosites_averaged=sites)
        nprof = model.noise_profile(raw, exposure_time_s)
        noise_profiles.append(nprof)
        write_dng(out / rel, raw.mosaic, cfa_pattern=raw.cfa_pattern,
                  black_level=raw.black_level, white_level=raw.white_level, iso=iso,
                  exposure_time_s=exposure_time_s, f_number=f_number, focal_length_mm=focal,
                  **dng_identity(profile), color_matrix=profile.color_matrix,
                  as_shot_neutral=profile.as_shot_neutral, noise_profile=nprof)
        scales.append(raw.dn_scale)
        return rel

    noise_profiles: list[list[float]] = []
    scales: list[int] = []

    total = 2 + 2 * len(fractions)
    bar = progress_bar(total=total, desc="flatfield frames", unit="frame", disable=not progress)
    dark = []
    for j in range(2):
        dark.append(frame(0.0, (0, j), f"dark/dark_{j}.dng"))
        bar.update()
    level_records = []
    for i, frac in enumerate(fractions):
        photons_mean = float(frac * sat_photons)
        frames = []
        for j in range(2):
            frames.append(frame(photons_mean, (i + 1, j), f"levels/level_{i:02d}_{j}.dng"))
            bar.update()
        level_records.append({"index": i, "photons_mean": photons_mean,
                              "exposure_time_s": exposure_time_s, "frames": frames})
    bar.close()
    record = {
        "format": FLATFIELD_FORMAT,
        "format_version": 1,
        "sensor": profile.summary(),
        "iso": iso,
        "exposure_time_s": exposure_time_s,
        "width": w, "height": h,
        "cfa_pattern": profile.cfa_pattern,
        "pedestal_dn": int(ped),
        "black_level": black,
        "white_level": profile.white_level_dn,
        "seed": seed,
        "photosites": sites.to_dict(),
        "dn_scale": scales[0],
        "dng": {**dng_identity(profile), "noise_profile": noise_profiles[0]},
        "illumination": ("uniform 500-600 nm (green band) light on the bare sensor (no lens); "
                         "photons_mean: green-band photons per pixel over the exposure"),
        "nominal": {
            "gain_dn_per_e": model.gain_dn_per_e(iso),
            "read_noise_e": model.read_noise_e(iso),
            "read_noise_components_e": {
                "pre_amplifier": profile.read_noise_pre_e,
                "post_amplifier": model.read_noise_post_dn() / model.gain_dn_per_e(iso),
                "row": profile.row_noise_e,
            },
            "dark_current_e_per_s": profile.dark_current_e_per_s,
            "dark_noise_e": math.sqrt(model.read_noise_e(iso) ** 2
                                      + profile.dark_current_e_per_s * exposure_time_s),
            "saturation_e": sat_e,
            "saturation_photons": sat_photons,
            "full_well_e": profile.full_well_e,
            "quantum_efficiency": {c: float(qe[CHANNEL_INDEX[c], CHANNEL_INDEX["G"]])
                                   for c in "RGB"},
            "site": site_nominal(model, sites, iso, exposure_time_s, scales[0]),
        },
        "dark_frames": dark,
        "levels": level_records,
    }
    write_json(out / "flatfield.json", record)
    return record


def site_nominal(model: SensorModel, sites, iso: float, exposure_time_s: float,
                 dn_scale: int) -> dict[str, Any]:
    """What the model says of one output site per channel: gain (K / n) and dark variance
    (:meth:`synth.sensor.model.SensorModel.site_noise`)."""
    noise = model.site_noise(iso, exposure_time_s, sites, dn_scale)
    gains, dark = noise.site_gain_dn_per_e(), noise.dark_variance_dn2()
    out: dict[str, Any] = {"photosites": list(sites.counts), "rows": sites.rows,
                           "model": sites.model, "dn_scale": dn_scale,
                           "gain_dn_per_e": {}, "dark_variance_dn2": {}}
    for c in "RGB":
        i = CHANNEL_INDEX[c]
        out["gain_dn_per_e"][c] = gains[i]
        out["dark_variance_dn2"][c] = dark[i]
    return out


def _read_planes(path: Path, channel: str) -> tuple[np.ndarray, float]:
    """The sites of one colour of a DNG (rawpy) as float64, and the file's black level."""
    import rawpy

    from rawsight_format.rawmeta import cfa_pattern_string

    try:
        with rawpy.imread(str(path)) as raw:
            img = raw.raw_image_visible.astype(np.float64)
            pattern = cfa_pattern_string(raw.raw_pattern, raw.color_desc)
            black = float(np.mean(raw.black_level_per_channel))
    except (rawpy.LibRawError, OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the frame ({exc})") from None
    if pattern is None:
        raise InputError(f"{path}: no CFA pattern")
    ch = cfa_channels(pattern)
    parts = [img[dy::2, dx::2].ravel() for dy in (0, 1) for dx in (0, 1)
             if ch[dy, dx] == CHANNEL_INDEX[channel]]
    return np.concatenate(parts), black


def _pair_stats(root: Path, frames, channel: str, dn_scale: int = 1) -> tuple[float, float]:
    """Mean (DN) and temporal variance (DN^2) of a pair of frames (stored units / dn_scale)."""
    a, _ = _read_planes(root / frames[0], channel)
    b, _ = _read_planes(root / frames[1], channel)
    a, b = a / dn_scale, b / dn_scale
    return 0.5 * (a.mean() + b.mean()), 0.5 * float(np.var(a - b))


def analyse_flatfield(out_dir: str | os.PathLike, *, channel: str = "G",
                      plot: bool = True) -> dict[str, Any]:
    """EMVA 1288 analysis of :func:`write_flatfield`'s output (frames read via rawpy).

    Returns (and writes as ``analysis.json``, with ``photon_transfer.png``): the measured
    ``gain_dn_per_e``, ``read_noise_e`` (temporal dark noise), ``saturation_e``,
    ``quantum_efficiency``, per-level ``mean_dn`` / ``variance_dn2``, and the nominal
    values of ``flatfield.json`` beside them.
    """
    from rawsight_format.jsonio import write_json

    root = Path(out_dir)
    try:
        import json

        record = json.loads((root / "flatfield.json").read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{root / 'flatfield.json'}: cannot read it ({exc})") from None
    for rel in [*record["dark_frames"], *(f for lv in record["levels"] for f in lv["frames"])]:
        p = Path(rel)
        if p.is_absolute() or ".." in p.parts:
            raise InputError(f"{root}: frame path {rel!r} leaves the folder")
    from .dng import read_noise_profile
    from .photosites import row_noise_variance_e2

    scale = int(record.get("dn_scale", 1))
    sites = record.get("photosites", {"counts_rgb": [1, 1, 1], "rows": 1})
    ci = CHANNEL_INDEX[channel]
    n = int(sites["counts_rgb"][ci])
    mu_dark, var_dark = _pair_stats(root, record["dark_frames"], channel, scale)
    photons = np.array([lv["photons_mean"] for lv in record["levels"]])
    stats = np.array([_pair_stats(root, lv["frames"], channel, scale)
                      for lv in record["levels"]])
    mu, var = stats[:, 0], stats[:, 1]
    i_sat = int(np.argmax(var))
    mu_sat = float(mu[i_sat])
    x = mu - mu_dark
    y = var - var_dark
    lin = (x > 0) & (x <= LINEAR_RANGE * (mu_sat - mu_dark)) & (np.arange(len(x)) < i_sat)
    if lin.sum() < 3:
        raise InputError(f"{root}: fewer than 3 levels in the linear range; use more --levels")
    gain = float((x[lin] * y[lin]).sum() / (x[lin] ** 2).sum())
    k_ph = gain * n  # the photosite's gain: the slope of an n-photosite mean is K / n
    # Temporal dark noise of one photosite: quantisation (1/12 per photosite, averaged, plus
    # the storage step) removed; row noise averages over rows, not photosites, so the
    # profile's row share of the site is taken out before scaling by n and added back.
    quant = QUANTISATION_VARIANCE_DN2 / n + (1.0 / (12.0 * scale ** 2) if scale > 1 else 0.0)
    row_e = float(record["nominal"]["read_noise_components_e"].get("row", 0.0))
    row_site_dn2 = k_ph ** 2 * row_noise_variance_e2(row_e, int(sites.get("rows", 1)))[ci]
    read_var_dn2 = max(var_dark - quant - row_site_dn2, 0.0) * n + (k_ph * row_e) ** 2
    read_noise_e = math.sqrt(read_var_dn2) / k_ph
    sat_e = (mu_sat - mu_dark) / k_ph
    # The clip plateau: the mean of the brightest level (every pixel saturated).
    plateau_e = (float(mu[-1]) - mu_dark) / k_ph
    # Quantum efficiency: responsivity R = K * eta, the slope of mu_y - mu_dark on photons.
    resp = float((photons[lin] * x[lin]).sum() / (photons[lin] ** 2).sum())
    qe = resp / k_ph
    # The measurement as a DNG NoiseProfile (variance of x = (v - B) / (W - B)) and the tag.
    span = float(record["white_level"] - record["black_level"])
    tag = read_noise_profile(root / record["dark_frames"][0])
    noise_prof = {
        "measured": {"S": gain / span, "O": var_dark / span ** 2},
        "tag": None if tag is None else {"S": tag[2 * ci] if len(tag) == 6 else tag[0],
                                         "O": tag[2 * ci + 1] if len(tag) == 6 else tag[1]},
        "tag_values": tag,
    }
    result = {
        "channel": channel,
        "photosites_averaged": n,
        "dn_scale": scale,
        "gain_dn_per_e": gain,
        "photosite_gain_dn_per_e": k_ph,
        "read_noise_e": read_noise_e,
        "dark_mean_dn": mu_dark,
        "dark_variance_dn2": var_dark,
        "saturation_e": sat_e,
        "saturation_mean_dn": mu_sat,
        "saturation_photons": sat_e / qe,
        "saturation_plateau_e": plateau_e,
        "quantum_efficiency": qe,
        "linear_range_levels": [int(i) for i in np.flatnonzero(lin)],
        "levels": [{"photons_mean": float(p), "mean_dn": float(m), "variance_dn2": float(v)}
                   for p, m, v in zip(photons, mu, var)],
        "noise_profile": noise_prof,
        "nominal": record["nominal"],
        "iso": record["iso"],
        "sensor": record["sensor"]["name"],
    }
    write_json(root / "analysis.json", result)
    if plot:
        plot_photon_transfer(result, root / "photon_transfer.png")
    return result


def plot_photon_transfer(result: Mapping[str, Any], path: str | os.PathLike) -> Path:
    """Photon-transfer curve (variance vs mean, log-log) and response curve, as PNG."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rawsight_format.atomic import atomic_write_bytes

    levels = result["levels"]
    mu = np.array([lv["mean_dn"] for lv in levels]) - result["dark_mean_dn"]
    var = np.array([lv["variance_dn2"] for lv in levels])
    ph = np.array([lv["photons_mean"] for lv in levels])
    k = result["gain_dn_per_e"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    ok = mu > 0
    a.loglog(mu[ok], var[ok], "o", label="measured")
    xs = np.geomspace(max(mu[ok].min(), 1e-1), mu.max(), 100)
    a.loglog(xs, result["dark_variance_dn2"] + k * xs, "-",
             label=f"K = {k:.4f} DN/e-, read noise {result['read_noise_e']:.2f} e-")
    a.axvline(result["saturation_mean_dn"] - result["dark_mean_dn"], ls=":", c="grey",
              label="saturation")
    a.set_xlabel("mean - dark (DN)")
    a.set_ylabel("temporal variance (DN^2)")
    a.set_title(f"photon transfer, {result['sensor']} ISO {result['iso']:g}")
    a.legend(fontsize=8)
    b.plot(ph, mu, "o-")
    b.set_xlabel("photons per pixel (green band)")
    b.set_ylabel("mean - dark (DN)")
    b.set_title(f"response, QE {result['quantum_efficiency']:.3f}")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
