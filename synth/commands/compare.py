"""``synth compare``: how far two raw datasets are apart, panel by panel."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare",
        help="compare two datasets or sets of raw files (noise, levels, clipping, settings, labels)",
        description="Side by side: noise-level curves per ISO, per-channel raw level histograms "
                    "(fraction of white), clipped fractions at black and white, camera-setting "
                    "histograms, class counts and box sizes. Writes DIR/compare.png (one page) "
                    "and DIR/compare.json (one distance per panel).",
    )
    p.add_argument("a", help="dataset folder (manifest.json), folder of raw files, or a raw file")
    p.add_argument("b", help="the same for the other side")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--min-images", type=int, default=1,
                   help="images an ISO needs on a side for its noise curve (default 1)")
    p.add_argument("--block", type=int, default=8,
                   help="noise block side in Haar coefficients (default 8; 4 for tiny images)")
    p.add_argument("--no-plot", action="store_true", help="only write compare.json")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..analysis.compare import compare
    from ..errors import InputError

    if args.min_images < 1 or args.block < 2:
        raise InputError("--min-images must be >= 1 and --block >= 2")
    result = compare(args.a, args.b, args.out, min_images=args.min_images, block=args.block,
                     plot=not args.no_plot,
                     report=lambda s: print(f"synth compare: {s}", file=sys.stderr))
    print(f"A {result['a']['images']} images, B {result['b']['images']} images -> {args.out}")
    for key, dist in result["distances"].items():
        print(f"  {key:>16}: {'n/a' if dist is None else f'{dist:.4g}'}")
    return 0
