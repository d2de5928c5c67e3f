"""``synth calibrate``: a sensor profile from a user's own raw photos."""

from __future__ import annotations

import argparse
import json
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "calibrate",
        help="estimate a sensor profile (noise vs ISO) from ordinary raw photos",
        description="Estimate the noise-level function var = S x + O per ISO and CFA channel "
                    "from smooth areas of ordinary raw photos (no flat fields, no chart), fit "
                    "conversion gain against ISO and read noise before / after the gain, and "
                    "write a profile synth generate --sensor accepts. Values the photos "
                    "cannot give come from --base with their sources.",
    )
    p.add_argument("raw", nargs="+", help="raw files (DNG, NEF, CR2, RW2, ... any LibRaw reads)")
    p.add_argument("--out", required=True, help="profile .yaml to write")
    p.add_argument("--base", default=None,
                   help="profile for what the photos cannot give (name or .yaml); default: "
                        "nikon-d3200 as a stand-in, every copied value marked assumption")
    p.add_argument("--name", default=None, help="profile name (default: from --out)")
    p.add_argument("--block", type=int, default=8,
                   help="block side in Haar coefficients (default 8 = 32 x 32 raw pixels)")
    p.add_argument("--paired", action="store_true",
                   help="pair frames of one static scene at one brightness (synth datasets: "
                        "the same render, from the meta files; other raw files: the same "
                        "camera, size, ISO and exposure time and a difference that is noise "
                        "alone) and take each frame's noise from what it does not share with "
                        "its partner: texture cancels")
    p.add_argument("--pairs", default=None, metavar="FILE",
                   help="say the groups by hand: a text file, one group of raw paths a line "
                        "(relative to the file's folder; implies --paired)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def print_summary(summary: dict) -> None:
    print(f"wrote {summary['profile']} from {summary['files_used']} of "
          f"{summary['files_read']} files read")
    for iso, entry in summary["iso"].items():
        cells = "  ".join(
            f"{c}: S {v['S']:.4g} O {v['O']:.4g}"
            f"{'' if entry['blocks'][c].get('O_pinned') else ' (O not pinned)'} "
            f"({v['blocks']} blocks of {entry['blocks'][c]['block']}, residual "
            f"{v['residual']:.3f})" for c, v in entry["curves"].items())
        paired = f", {entry['paired_files']} paired" if entry.get("paired_files") else ""
        print(f"  ISO {iso} ({entry['files']} files{paired})  {cells}")
    for key, fit in summary["fits"].items():
        print(f"  {key}: {fit['value']} ({fit['files']} files, residual {fit['residual']:.3f})")
    if "pairing" in summary:
        groups, alone = summary["pairing"]["groups"], summary["pairing"]["alone"]
        print(f"  paired: {sum(len(g['pairs']) for g in groups)} files in {len(groups)} groups; "
              f"{len(alone)} taken alone (--json names them)")


def run(args: argparse.Namespace) -> int:
    from ..analysis.calibration.calibrate import calibrate
    from ..errors import InputError

    if args.block < 2:
        raise InputError(f"--block must be at least 2, got {args.block}")
    summary = calibrate(args.raw, args.out, base=args.base, name=args.name, block=args.block,
                        paired=args.paired, pairs_file=args.pairs,
                        report=lambda s: print(f"synth calibrate: {s}", file=sys.stderr))
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print_summary(summary)
    return 0
