"""darktable's Nikon D3200 noise profile against the D3200 sensor profile, ISO by ISO.

darktable (``data/noiseprofiles.json``, "nikon d3200 by Aurelien Deharbe", copied with its
convention in ``scenes/sensors/reference/darktable-nikon-d3200-noise.json``) gives per ISO
``variance = a x + b`` with ``x = (v - black) / (white - black)``, measured on the HH band
of a PPG-demosaiced, white-balanced raw (not per photosite). Its *ISO scaling* is free of
that convention's constant factors: the ratio ``a(ISO) / a(100)`` is the conversion gain's
ratio, which the profile makes ``ISO / 100``; ``b(ISO) / b(100)`` is the read noise's,
which the profile makes ``(K^2 pre^2 + post_dn^2 + 1/12)`` relative to ISO 100. The same
ratios are fitted here the way ``synth calibrate`` fits the model across ISOs
(:func:`synth.analysis.calibration.sensorfit.fit_read_noise` on darktable's green ``a``, ``b``
rescaled to per-photosite DN^2 with the PPG/HH transfer factor of
``bench_noise_realism.py``).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_darktable_scaling.py [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
REFERENCE = ROOT / "scenes/sensors/reference/darktable-nikon-d3200-noise.json"


def scaling_table() -> dict:
    from synth.sensor.model import SensorModel, load_profile

    ref = json.loads(REFERENCE.read_text())
    model = SensorModel(load_profile("nikon-d3200"))
    p = model.profile
    span = float(p.white_level_dn - p.black_level_dn)
    isos = sorted(int(k) for k in ref["iso"])
    a100 = np.array(ref["iso"]["100"]["a_rgb"])
    b100 = np.array(ref["iso"]["100"]["b_rgb"])

    def model_o(iso: float) -> float:
        k = model.gain_dn_per_e(iso)
        return (k * k * p.read_noise_pre_e ** 2 + model.read_noise_post_dn() ** 2 + 1 / 12) / span ** 2

    rows = []
    for iso in isos:
        a = np.array(ref["iso"][str(iso)]["a_rgb"])
        b = np.array(ref["iso"][str(iso)]["b_rgb"])
        rows.append({"iso": iso, "a_ratio_rgb": (a / a100).tolist(), "profile_a_ratio": iso / 100,
                     "b_ratio_rgb": (b / b100).tolist(), "profile_b_ratio": model_o(iso) / model_o(100)})
    # Log-log slopes over ISO 100-6400 (the native range): 1 = proportional to ISO.
    native = [r for r in rows if r["iso"] <= 6400]
    x = np.log([r["iso"] for r in native])
    slopes_a = [float(np.polyfit(x, np.log([r["a_ratio_rgb"][c] for r in native]), 1)[0]) for c in range(3)]
    slopes_b = [float(np.polyfit(x, np.log([r["b_ratio_rgb"][c] for r in native]), 1)[0]) for c in range(3)]
    # Green b / a^2 = (pre^2 + post^2 / K^2) in units of the transfer factor: the model's
    # read noise split, fitted across ISOs with K from a.
    g_a = np.array([r["a_ratio_rgb"][1] for r in native]) * a100[1]
    g_b = np.array([ref["iso"][str(r["iso"])]["b_rgb"][1] for r in native])
    k_rel = g_a / g_a[0]                      # K(ISO) / K(100) as darktable measures it
    y = g_b / g_b[0]                          # b(ISO) / b(100)
    design = np.stack([k_rel ** 2, np.ones_like(k_rel)], axis=1)
    (pre_share, post_share), *_ = np.linalg.lstsq(design, y, rcond=None)
    k100 = model.gain_dn_per_e(100)
    model_pre_share = k100 ** 2 * p.read_noise_pre_e ** 2 / (model_o(100) * span ** 2)
    return {"source": ref["source"], "convention": ref["convention"], "rows": rows,
            "loglog_slope_a_rgb": slopes_a, "loglog_slope_b_rgb": slopes_b,
            "green_b_pre_gain_share_at_100": float(pre_share / (pre_share + post_share)),
            "profile_pre_gain_share_at_100": float(model_pre_share)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    res = scaling_table()
    print(f"darktable {res['source']['repo']}@{res['source']['commit'][:10]}: {res['convention']}\n")
    print(f"{'ISO':>6} | a(ISO)/a(100) R G B          profile | b(ISO)/b(100) R G B           profile")
    for r in res["rows"]:
        a, b = r["a_ratio_rgb"], r["b_ratio_rgb"]
        print(f"{r['iso']:>6} | {a[0]:7.2f} {a[1]:7.2f} {a[2]:7.2f}  {r['profile_a_ratio']:7.2f} | "
              f"{b[0]:7.2f} {b[1]:7.2f} {b[2]:7.2f}  {r['profile_b_ratio']:7.2f}")
    print(f"\nlog-log slope vs ISO (100-6400): a {np.round(res['loglog_slope_a_rgb'], 3).tolist()} "
          f"(profile 1), b {np.round(res['loglog_slope_b_rgb'], 3).tolist()}")
    print(f"share of b at ISO 100 that scales with K^2 (read noise before the gain): darktable G "
          f"{res['green_b_pre_gain_share_at_100']:.3f}, profile {res['profile_pre_gain_share_at_100']:.3f}")
    if args.json:
        args.json.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
