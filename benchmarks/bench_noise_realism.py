"""The sensor model's noise against real Nikon D3200 measurements (darktable's noise profile).

darktable ships per-ISO Poisson-Gaussian fits ``variance = a x + b`` measured on real raw
files (``data/noiseprofiles.json``, entry "nikon d3200 by Aurelien Deharbe"). They are
**not** per-photosite raw variances: darktable's procedure (``tools/noise/
darktable-gen-noiseprofile`` + ``tools/noise/noiseprofile.c``) exports the raw through
darktable-cli with ``tools/noise/profiling-shot.xmp`` (raw normalised to
``(v - black) / (white - black)``, white balance module, default demosaic (PPG), linear
input/output profiles, no sharpening or curves) to a float PFM, takes a one-level Haar
transform of each colour plane (2 x 2 blocks), bins the HH coefficients by the LL
brightness (300 bins), estimates ``std = median(|HH|) / 0.6745`` per bin, and fits
``std^2 = a x + b`` (gnuplot, weights ``count^2``; x up to 0.35 R, 0.8 G, 0.5 B). For white
raw noise the HH band of a plane carries 1/4 of the pixel variance, less after demosaicing
(which correlates neighbouring pixels). So this benchmark compares like with like twice:

1. **Darktable's procedure on the model**: a grey ramp is exposed through
   ``SensorModel.photons_to_raw`` (single photosites, as in a real NEF), normalised,
   PPG-demosaiced, Haar/MAD-binned and fitted exactly as darktable does; the fitted
   ``(a, b)`` are compared with darktable's at each ISO. Green is the independent channel:
   darktable normalises white balance to green, and the D3200 entry's R and B slopes
   (1.35x and 2.3x green) show the white balance of its profiling shot was applied
   (raw shot noise has one slope for all CFA colours), so R and B also measure that shot's
   white balance.
2. **Per photosite and per 300 x 200 benchmark site**: darktable's ``(a, b)`` divided by
   the transfer factor ``f_c`` of its measurement (HH variance / photosite variance for
   white noise through PPG, simulated here) give per-photosite ``(S, O)``; the model's
   come from its own DNG NoiseProfile code (``synth.sensor.model.SensorModel.noise_profile``).
   The 300 x 200 frame averages ``n`` = (100, 201, 100) photosites per site
   (``--photosites-averaged area``), so darktable's per-photosite ``(S, O)`` / ``n`` is what
   a real D3200 frame averaged to that size would have (row noise is 0 in the profile).

A flat-patch simulation at ISO 400 (two frames, temporal variance of their difference)
cross-checks the model's NoiseProfile formula for single and binned sites.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_noise_realism.py [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: darktable data/noiseprofiles.json, maker "Nikon", model "D3200" (comment "nikon d3200 by
#: Aurelien Deharbe"), repository darktable-org/darktable, commit
#: 0001d6291804c66d63078fa3bc248fa827c48e9e, licence GPL-3.0 (darktable's data files).
#: ISO -> (a [R, G, B], b [R, G, B]); x = (v - black) / (white - black). ISO 12800 (Hi 1,
#: a boost setting) is in the file too and left out here.
DARKTABLE_D3200 = {int(iso): (v["a_rgb"], v["b_rgb"]) for iso, v in json.loads(
    (ROOT / "scenes/sensors/reference/darktable-nikon-d3200-noise.json").read_text())["iso"].items()}
DARKTABLE_SOURCE = json.loads(
    (ROOT / "scenes/sensors/reference/darktable-nikon-d3200-noise.json").read_text())["source"]
#: darktable's fit ranges (tools/noise/darktable-gen-noiseprofile: gnuplot xrange per channel).
FIT_XMAX = (0.35, 0.8, 0.5)
N_BINS = 300
CHANNELS = "RGB"
EXPOSURE_TIME_S = 0.01


# --------------------------------------------------------------------------- darktable's method


def ppg_demosaic(mosaic: np.ndarray) -> np.ndarray:
    """PPG demosaic of an RGGB mosaic (darktable's default, ``demosaic_ppg``), H x W x 3."""
    h, w = mosaic.shape
    p = 3
    m = np.pad(mosaic, p, mode="reflect")

    def s(a, dy, dx):
        return a[p + dy:p + dy + h, p + dx:p + dx + w]

    yy, xx = np.mgrid[0:h, 0:w]
    ch = np.where(yy % 2 == 0, np.where(xx % 2 == 0, 0, 1), np.where(xx % 2 == 0, 1, 2))
    pc = mosaic
    pxm, pxM, pxm2, pxM2, pxm3, pxM3 = (s(m, 0, -1), s(m, 0, 1), s(m, 0, -2), s(m, 0, 2),
                                        s(m, 0, -3), s(m, 0, 3))
    pym, pyM, pym2, pyM2, pym3, pyM3 = (s(m, -1, 0), s(m, 1, 0), s(m, -2, 0), s(m, 2, 0),
                                        s(m, -3, 0), s(m, 3, 0))
    guessx = (pxm + pc + pxM) * 2.0 - pxM2 - pxm2
    diffx = (np.abs(pxm2 - pc) + np.abs(pxM2 - pc) + np.abs(pxm - pxM)) * 3.0 \
        + (np.abs(pxM3 - pxM) + np.abs(pxm3 - pxm)) * 2.0
    guessy = (pym + pc + pyM) * 2.0 - pyM2 - pym2
    diffy = (np.abs(pym2 - pc) + np.abs(pyM2 - pc) + np.abs(pym - pyM)) * 3.0 \
        + (np.abs(pyM3 - pyM) + np.abs(pym3 - pym)) * 2.0
    gy = np.clip(guessy * 0.25, np.minimum(pym, pyM), np.maximum(pym, pyM))
    gx = np.clip(guessx * 0.25, np.minimum(pxm, pxM), np.maximum(pxm, pxM))
    g = np.where(ch == 1, mosaic, np.where(diffx > diffy, gy, gx))
    gp = np.pad(g, p, mode="reflect")
    out = np.zeros((h, w, 3))
    out[..., 1] = g
    # At green sites: the colour left/right and the one above/below.
    horiz = (s(m, 0, -1) + s(m, 0, 1) + 2.0 * g - s(gp, 0, -1) - s(gp, 0, 1)) * 0.5
    vert = (s(m, -1, 0) + s(m, 1, 0) + 2.0 * g - s(gp, -1, 0) - s(gp, 1, 0)) * 0.5
    g_rrow = (ch == 1) & (yy % 2 == 0)  # R left/right, B above/below
    g_brow = (ch == 1) & (yy % 2 == 1)  # B left/right, R above/below
    # At R and B sites: the other colour from the diagonals.
    g1 = s(m, -1, -1) + s(m, 1, 1) + 2.0 * g - s(gp, -1, -1) - s(gp, 1, 1)
    d1 = np.abs(s(m, -1, -1) - s(m, 1, 1)) + np.abs(s(gp, -1, -1) - g) + np.abs(s(gp, 1, 1) - g)
    g2 = s(m, -1, 1) + s(m, 1, -1) + 2.0 * g - s(gp, -1, 1) - s(gp, 1, -1)
    d2 = np.abs(s(m, -1, 1) - s(m, 1, -1)) + np.abs(s(gp, -1, 1) - g) + np.abs(s(gp, 1, -1) - g)
    diag = np.where(d1 > d2, g2 * 0.5, np.where(d1 < d2, g1 * 0.5, (g1 + g2) * 0.25))
    out[..., 0] = np.where(ch == 0, mosaic, np.where(g_rrow, horiz, np.where(g_brow, vert, diag)))
    out[..., 2] = np.where(ch == 2, mosaic, np.where(g_rrow, vert, np.where(g_brow, horiz, diag)))
    return out


def haar_ll_hh(plane: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """LL and HH of darktable's one-level decimated Haar lifting (``noiseprofile.c``)."""
    x00, x01 = plane[0::2, 0::2], plane[0::2, 1::2]
    x10, x11 = plane[1::2, 0::2], plane[1::2, 1::2]
    ll = (x00 + x01 + x10 + x11) / 4.0
    hh = (x11 - x10 - x01 + x00) / 4.0
    return ll, hh


def binned_noise(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per channel and LL bin: x = bin / 300, std = median(|HH|) / 0.6745, count."""
    rgb = np.maximum(rgb, 0.0)  # read_pfm clamps negative values to 0
    x = np.arange(N_BINS) / N_BINS
    std = np.zeros((3, N_BINS))
    cnt = np.zeros((3, N_BINS))
    for c in range(3):
        ll, hh = haar_ll_hh(rgb[..., c])
        b = np.clip((ll * N_BINS).astype(int), 0, N_BINS - 1).ravel()
        a = np.abs(hh).ravel()
        order = np.argsort(b, kind="stable")
        b, a = b[order], a[order]
        edges = np.searchsorted(b, np.arange(N_BINS + 1))
        for i in range(N_BINS):
            lo, hi = edges[i], edges[i + 1]
            if hi > lo:
                # kth_smallest at ((n & 1) ? n / 2 : n / 2 - 1): the lower median
                k = (hi - lo) // 2 if (hi - lo) % 2 else (hi - lo) // 2 - 1
                std[c, i] = np.partition(a[lo:hi], k)[k] / 0.6745
                cnt[c, i] = hi - lo
    return x, std, cnt


def darktable_fit(x, std, cnt) -> tuple[list[float], list[float]]:
    """gnuplot's ``fit a*x+b`` of std^2, sigma = 1 / max(0.01, count), x in [0, xmax]."""
    a_out, b_out = [], []
    for c in range(3):
        sel = x <= FIT_XMAX[c]
        wgt = np.maximum(0.01, cnt[c, sel]) ** 2
        xs, ys = x[sel], std[c, sel] ** 2
        sw, sx, sy = wgt.sum(), (wgt * xs).sum(), (wgt * ys).sum()
        sxx, sxy = (wgt * xs * xs).sum(), (wgt * xs * ys).sum()
        a = (sw * sxy - sx * sy) / (sw * sxx - sx * sx)
        a_out.append(float(a))
        b_out.append(float((sy - a * sx) / sw))
    return a_out, b_out


def transfer_factors(rng: np.random.Generator, size: int = 512) -> list[float]:
    """HH variance (MAD estimate) / photosite variance of white raw noise through PPG."""
    sigma = 1e-3
    mosaic = 0.3 + sigma * rng.standard_normal((size, size))
    rgb = ppg_demosaic(mosaic)
    out = []
    for c in range(3):
        _, hh = haar_ll_hh(rgb[..., c])
        s = np.median(np.abs(hh)) / 0.6745
        out.append(float((s / sigma) ** 2))
    return out


# --------------------------------------------------------------------------- the model


def model_profiles(model, iso: float, width: int, height: int, rng) -> tuple[list, list]:
    """The model's NoiseProfile (S, O per R, G, B) for single photosites and the area model."""
    from synth.sensor.photosites import area_photosites

    p = model.profile
    photons = np.full((2, 2, 3), 10.0)
    single = model.photons_to_raw(photons, iso, EXPOSURE_TIME_S, rng, photosites_averaged=1)
    sites = area_photosites(p.width, p.height, width, height)
    binned = model.photons_to_raw(photons, iso, EXPOSURE_TIME_S, rng, photosites_averaged=sites)
    return (model.noise_profile(single, EXPOSURE_TIME_S),
            model.noise_profile(binned, EXPOSURE_TIME_S))


def model_darktable_fit(model, iso: float, rng, height: int = 512, width: int = 768
                        ) -> tuple[list[float], list[float]]:
    """darktable's profiling procedure applied to a grey ramp exposed through the model."""
    p = model.profile
    qe = np.asarray(p.colour_response)
    ramp = (np.arange(width) + 0.5) / width
    e_top = 0.95 * model.saturation_e(iso)  # green reaches 95 % of white at the right edge
    grey = e_top / float(qe[1].sum())
    photons = np.broadcast_to((ramp * grey)[None, :, None], (height, width, 3)).copy()
    frame = model.photons_to_raw(photons, iso, EXPOSURE_TIME_S, rng, photosites_averaged=1)
    x = (frame.mosaic_dn() - frame.black_level) / (frame.white_level - frame.black_level)
    return darktable_fit(*binned_noise(ppg_demosaic(x)))


def flat_crosscheck(model, iso: float, rng, width: int = 300, height: int = 200) -> list[dict]:
    """Temporal variance of flat patches vs the model's NoiseProfile, single and area sites."""
    from synth.sensor.model import cfa_channel_map
    from synth.sensor.photosites import area_photosites

    p = model.profile
    qe = np.asarray(p.colour_response)
    rows = []
    for label, sites in (("single", 1), ("area", area_photosites(p.width, p.height, width, height))):
        for frac in (0.05, 0.4):
            grey = frac * model.saturation_e(iso) / float(qe[1].sum())
            photons = np.full((64, 64, 3), grey)
            f1 = model.photons_to_raw(photons, iso, EXPOSURE_TIME_S, rng, photosites_averaged=sites)
            f2 = model.photons_to_raw(photons, iso, EXPOSURE_TIME_S, rng, photosites_averaged=sites)
            span = (f1.white_level - f1.black_level) / f1.dn_scale
            v1 = (f1.mosaic_dn() - f1.black_level / f1.dn_scale) / span
            v2 = (f2.mosaic_dn() - f2.black_level / f2.dn_scale) / span
            prof = model.noise_profile(f1, EXPOSURE_TIME_S)
            chmap = cfa_channel_map(f1.cfa_pattern, *v1.shape)
            for c in range(3):
                sel = chmap == c
                mean = 0.5 * float(v1[sel].mean() + v2[sel].mean())
                measured = float(np.var(v1[sel] - v2[sel]) / 2.0)
                predicted = prof[2 * c] * mean + prof[2 * c + 1]
                rows.append({"sites": label, "channel": CHANNELS[c], "level": frac,
                             "x": mean, "measured_var": measured, "predicted_var": predicted,
                             "ratio": measured / predicted})
    return rows


# --------------------------------------------------------------------------- the comparison


def compare(width: int = 300, height: int = 200, seed: int = 0) -> dict:
    from synth.sensor.model import SensorModel, load_profile
    from synth.sensor.photosites import area_photosites

    rng = np.random.default_rng(seed)
    model = SensorModel(load_profile("nikon-d3200"))
    p = model.profile
    span = float(p.white_level_dn - p.black_level_dn)
    counts = area_photosites(p.width, p.height, width, height).counts
    f = transfer_factors(rng)
    out = {"darktable_source": DARKTABLE_SOURCE, "transfer_factors_ppg_hh": f,
           "photosites_area": list(counts), "white_level_dn": p.white_level_dn,
           "output_size": [width, height], "iso": {}}
    for iso, (a_dt, b_dt) in DARKTABLE_D3200.items():
        single, binned = model_profiles(model, iso, width, height, rng)
        a_m, b_m = model_darktable_fit(model, iso, rng)
        row = {"darktable": {"a": a_dt, "b": b_dt},
               "model_darktable_method": {"a": a_m, "b": b_m},
               "ratio_a_model_over_darktable": [a_m[c] / a_dt[c] for c in range(3)],
               "ratio_b_model_over_darktable": [b_m[c] / b_dt[c] for c in range(3)],
               "model_per_photosite": {"S": single[0::2], "O": single[1::2]},
               "darktable_per_photosite": {"S": [a_dt[c] / f[c] for c in range(3)],
                                           "O": [b_dt[c] / f[c] for c in range(3)]},
               "model_binned": {"S": binned[0::2], "O": binned[1::2]}}
        row["darktable_binned"] = {
            "S": [row["darktable_per_photosite"]["S"][c] / counts[c] for c in range(3)],
            "O": [row["darktable_per_photosite"]["O"][c] / counts[c] for c in range(3)]}
        std = {}
        for key in ("model_binned", "darktable_binned"):
            std[key] = {str(lv): [math.sqrt(row[key]["S"][c] * lv + row[key]["O"][c]) * span
                                  for c in range(3)] for lv in (0.01, 0.1, 0.5)}
        row["binned_std_dn"] = std
        out["iso"][iso] = row
    out["flat_crosscheck_iso400"] = flat_crosscheck(model, 400, rng, width, height)
    return out


def print_report(res: dict) -> None:
    f = res["transfer_factors_ppg_hh"]
    print(f"darktable D3200: {res['darktable_source']['repo']}@{res['darktable_source']['commit'][:10]}"
          f" {res['darktable_source']['path']}")
    print(f"transfer factor of darktable's measurement (HH var / photosite var, PPG): "
          f"R {f[0]:.4f}  G {f[1]:.4f}  B {f[2]:.4f}   (white noise, no demosaic: 0.25)")
    print(f"area photosites at {res['output_size'][0]}x{res['output_size'][1]}: "
          f"{tuple(res['photosites_area'])}\n")
    print("1. darktable's procedure on the model (PPG + Haar HH + fit), model / darktable:")
    print(f"{'ISO':>5} | {'a_dt G':>10} {'a_mod G':>10} {'ratio G':>7} {'R':>6} {'B':>6} | "
          f"{'b_dt G':>10} {'b_mod G':>10} {'ratio G':>7} {'R':>6} {'B':>6}")
    for iso, r in res["iso"].items():
        ra, rb = r["ratio_a_model_over_darktable"], r["ratio_b_model_over_darktable"]
        print(f"{iso:>5} | {r['darktable']['a'][1]:10.3e} {r['model_darktable_method']['a'][1]:10.3e}"
              f" {ra[1]:7.3f} {ra[0]:6.3f} {ra[2]:6.3f} | {r['darktable']['b'][1]:10.3e}"
              f" {r['model_darktable_method']['b'][1]:10.3e} {rb[1]:7.3f} {rb[0]:6.3f} {rb[2]:6.3f}")
    print("\n2. per photosite (model NoiseProfile vs darktable / transfer factor), green:")
    print(f"{'ISO':>5} | {'S model':>10} {'S dt':>10} {'ratio':>6} | {'O model':>10} {'O dt':>10}"
          f" {'ratio':>6} | binned std DN G at 1% / 10% / 50% of white: model vs darktable")
    for iso, r in res["iso"].items():
        sm, sd = r["model_per_photosite"]["S"][1], r["darktable_per_photosite"]["S"][1]
        om, od = r["model_per_photosite"]["O"][1], r["darktable_per_photosite"]["O"][1]
        s = r["binned_std_dn"]
        cells = "  ".join(f"{s['model_binned'][lv][1]:.2f}/{s['darktable_binned'][lv][1]:.2f}"
                          for lv in ("0.01", "0.1", "0.5"))
        print(f"{iso:>5} | {sm:10.3e} {sd:10.3e} {sm / sd:6.3f} | {om:10.3e} {od:10.3e}"
              f" {om / od:6.3f} | {cells}")
    print("\n   binned std (DN) at 10% of white, R G B: model | darktable-scaled")
    for iso, r in res["iso"].items():
        m, d = r["binned_std_dn"]["model_binned"]["0.1"], r["binned_std_dn"]["darktable_binned"]["0.1"]
        print(f"{iso:>5} | " + " ".join(f"{v:5.2f}" for v in m) + " | "
              + " ".join(f"{v:5.2f}" for v in d))
    print("\n3. flat patches at ISO 400 (temporal variance of two frames) vs the model's NoiseProfile:")
    for row in res["flat_crosscheck_iso400"]:
        print(f"   {row['sites']:>6} {row['channel']} x={row['x']:.4f}: measured {row['measured_var']:.3e}"
              f" predicted {row['predicted_var']:.3e} ratio {row['ratio']:.3f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", type=Path, help="also write the numbers here")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = compare(seed=args.seed)
    print_report(res)
    print(f"\n({time.perf_counter() - t0:.1f} s)")
    if args.json:
        args.json.write_text(json.dumps(res, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
