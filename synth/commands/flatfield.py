"""``synth flatfield``: the EMVA 1288 photon-transfer measurement, simulated."""

from __future__ import annotations

import argparse
import re

from ..errors import InputError


def parse_size(text: str) -> tuple[int, int]:
    """``"256x192"`` (width x height) -> ``(height, width)``."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text or "")
    if not m:
        raise InputError(f"--size must be WIDTHxHEIGHT, e.g. 256x256, got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if not (2 <= w <= 8192 and 2 <= h <= 8192) or w % 2 or h % 2:
        raise InputError(f"--size needs even sides in 2..8192, got {text!r}")
    return h, w


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "flatfield",
        help="simulate EMVA 1288 flat-field and dark frames (DNG) of a sensor at one ISO",
        description="Dark frames and, for each illumination level from dark to beyond "
                    "saturation, two uniform frames (DNG) plus flatfield.json; then the EMVA "
                    "1288 photon-transfer analysis (analysis.json, photon_transfer.png).",
    )
    p.add_argument("--sensor", required=True, help="sensor profile name or .yaml path")
    p.add_argument("--iso", type=float, required=True, help="ISO of the frames")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--levels", type=int, default=24, help="illumination levels (default 24, >= 8)")
    p.add_argument("--size", default="256x256", help="frame size WIDTHxHEIGHT (default 256x256)")
    p.add_argument("--pedestal", type=int, default=None,
                   help="DN added above the black level, recorded as the frames' black level "
                        "(default: enough for 5 sigma of dark noise)")
    p.add_argument("--exposure-time-s", type=float, default=0.01,
                   help="exposure time of every frame (default 0.01)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--photosites-averaged", default="single",
                   metavar="single|N|R,G,B|pascalraw|area",
                   help="photosites each site of the frames is the mean of, as synth generate "
                        "takes it: 'single' (default, EMVA 1288 of one photosite), N or R,G,B, "
                        "'pascalraw' = 25,50,25, 'area' = the footprint of a --size frame of "
                        "the whole sensor; the photon-transfer slope is then K / n")
    p.add_argument("--no-analysis", action="store_true", help="only write the frames")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..dataset.generate import check_output_folder
    from ..sensor.flatfield import analyse_flatfield, write_flatfield
    from ..sensor.model import SensorModel, load_profile

    profile = load_profile(args.sensor)
    SensorModel(profile).check_iso(args.iso)
    SensorModel(profile).check_exposure_time(args.exposure_time_s)
    size = parse_size(args.size)
    if args.seed < 0:
        raise InputError(f"--seed must be non-negative, got {args.seed}")
    from ..sensor.photosites import parse_photosites

    parse_photosites(args.photosites_averaged)  # a clear error before anything is written
    check_output_folder(Path(args.out))
    rec = write_flatfield(profile, args.iso, args.out, levels=args.levels, size=size,
                          pedestal=args.pedestal, exposure_time_s=args.exposure_time_s,
                          seed=args.seed, progress=not args.quiet,
                          photosites=args.photosites_averaged)
    n = rec["nominal"]
    print(f"synth flatfield: {args.out}: {2 + 2 * len(rec['levels'])} frames, "
          f"{profile.name} ISO {rec['iso']:g}, black level {rec['black_level']} "
          f"(pedestal {rec['pedestal_dn']} DN)")
    if args.no_analysis:
        return 0
    a = analyse_flatfield(args.out)
    nsite = a["photosites_averaged"]
    if nsite > 1:
        print(f"  site gain   {a['gain_dn_per_e']:.5f} DN/e-  (photosite gain / {nsite} = "
              f"{n['site']['gain_dn_per_e'][a['channel']]:.5f}; {a['channel']} sites average "
              f"{nsite} photosites)")
    print(f"  gain        {a['photosite_gain_dn_per_e']:.4f} DN/e-  "
          f"(profile {n['gain_dn_per_e']:.4f})")
    print(f"  read noise  {a['read_noise_e']:.3f} e-    (profile {n['dark_noise_e']:.3f})")
    print(f"  saturation  {a['saturation_e']:.0f} e-    (profile {n['saturation_e']:.0f}; "
          f"clip plateau {a['saturation_plateau_e']:.0f})")
    print(f"  QE (green)  {a['quantum_efficiency']:.3f}      "
          f"(profile {n['quantum_efficiency']['G']:.3f})")
    npf = a["noise_profile"]
    if npf["tag"] is not None:
        m, t = npf["measured"], npf["tag"]
        print(f"  NoiseProfile S {m['S']:.4g}  O {m['O']:.4g}  (tag S {t['S']:.4g}  "
              f"O {t['O']:.4g}; variance = S x + O, x = (v - black) / (white - black))")
    print(f"  {Path(args.out) / 'photon_transfer.png'}")
    return 0
