"""``synth render``: sample one street scene from a config and seed, render it with Mitsuba 3.

Writes ``radiance.exr`` (linear RGB radiance, W m^-2 sr^-1 nm^-1 per band),
``instances.png`` (16-bit instance ids), ``scene.json`` (everything sampled plus render
stats and the measured noise floor), ``labels.json`` and ``preview.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="render one procedural street scene to linear HDR radiance with exact labels",
        description="Sample a street scene (config + seed) and render it with Mitsuba 3: "
                    "radiance.exr, instances.png, scene.json, labels.json, preview.png.",
    )
    p.add_argument("--seed", type=int, required=True, help="scene and render seed (>= 0)")
    p.add_argument("--out", type=Path, required=True, help="output folder (created)")
    p.add_argument("--config", type=Path, default=None,
                   help="scene config YAML (default: scenes/street-library.yaml, library "
                        "models mixed in, when the asset library is installed; else "
                        "scenes/street.yaml, procedural)")
    p.add_argument("--width", type=int, default=600, help="image width, px (default 600)")
    p.add_argument("--height", type=int, default=400, help="image height, px (default 400)")
    p.add_argument("--spp", type=int, default=64, help="samples per pixel (default 64)")
    p.add_argument("--variant", default=None,
                   help="Mitsuba variant (default: synth.render.variant.choose_variant)")
    p.add_argument("--no-denoise", action="store_true", help="skip Open Image Denoise")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..library.scenes import asset_line, scene_library
    from ..render.renderer import MAX_SIDE_PX, MAX_SPP, Renderer, write_render
    from ..render.variant import KNOWN_VARIANTS, choose_variant
    from ..scene import load_scene_config, sample_scene

    # Validate everything before anything is written.
    if args.seed < 0 or args.seed >= 2**63:
        raise InputError(f"--seed {args.seed} is not allowed; allowed: an integer in [0, 2^63)")
    for name, value, hi in (("width", args.width, MAX_SIDE_PX), ("height", args.height, MAX_SIDE_PX),
                            ("spp", args.spp, MAX_SPP)):
        lo = 1 if name == "spp" else 4
        if not lo <= value <= hi:
            raise InputError(f"--{name} {value} is not allowed; allowed: an integer in [{lo}, {hi}]")
    if args.out.exists() and not args.out.is_dir():
        raise InputError(f"--out {args.out} exists and is not a folder")
    from .generate import config_from_args

    config_path = config_from_args(args)
    config = load_scene_config(config_path)
    library = scene_library(config, str(config_path))
    if args.variant is not None and args.variant not in KNOWN_VARIANTS:
        raise InputError(f"--variant {args.variant!r} is not a Mitsuba variant rawsight knows; "
                         f"choose one of {', '.join(KNOWN_VARIANTS)}")
    choice = choose_variant(override=args.variant) if args.variant else None
    scene = sample_scene(config, np.random.default_rng(args.seed), seed=args.seed,
                         library=library)
    overrides = {"denoise": False} if args.no_denoise else {}
    renderer = Renderer.from_config(config, choice, **overrides)
    result = renderer.render(scene, width=args.width, height=args.height, spp=args.spp,
                             seed=args.seed)
    paths = write_render(result, scene, args.out)
    s = result.stats
    summ = scene.summary()
    counts = {c: 0 for c in ("car", "person", "bicycle")}
    for lab in result.labels:
        counts[lab["class"]] += 1
    nf = s["noise_floor"]
    raw = nf.get("raw") or {}
    den = nf.get("denoised") or {}

    def pct(x):
        return "n/a" if x is None else f"{100 * x:.2f}%"

    print(f"synth render: seed {args.seed}, {summ['lighting']} "
          f"({summ['illuminance_lux']:.4g} lux), {summ['camera_mode']} camera, "
          f"{args.width}x{args.height} at {s['spp']} spp on {s['variant']}")
    print(f"  labels: {counts['car']} car, {counts['person']} person, {counts['bicycle']} bicycle"
          f" ({sum(1 for lab in result.labels if lab['difficult'])} difficult)")
    print(f"  {asset_line(scene)}")
    print(f"  noise floor (median per-pixel error): raw {pct(raw.get('median_rel_error'))}, "
          f"denoised {pct(den.get('median_rel_error'))}")
    print(f"  time: {s['seconds_total']:.2f} s ({s['seconds_render']:.2f} s in mi.render, "
          f"{s['subframes']} sub-frame(s))")
    print(f"  wrote {args.out}/: {', '.join(p.name for p in paths.values())}")
    print(f"  preview: {paths['preview.png']}")
    return 0
