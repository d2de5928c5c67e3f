"""``detector stats DIR``: classes, box sizes and camera settings of a dataset (JSON + PNG)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stats",
        help="objects per class, COCO box-size buckets, camera-setting histograms",
        description=(
            "Statistics of a canonical dataset: objects per class, box sizes in COCO's "
            "small/medium/large buckets, histograms of ISO, exposure time, F-number and "
            "focal length. Writes stats.json and stats.png (into DIR unless --out). An item "
            "whose meta or annotation file is bad gets one sentence naming the file and is "
            "left out; exit code 2 when any was."
        ),
    )
    p.add_argument("dataset", metavar="DIR", help="canonical dataset folder")
    p.add_argument("--split", help="only the ids of splits/SPLIT.txt")
    p.add_argument("--out", help="folder for stats.json and stats.png (default DIR)")
    p.add_argument("--bins", type=int, default=12, help="histogram bins (default 12)")
    p.add_argument("--json", action="store_true", help="print the JSON to stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rawsight_format.jsonio import write_report_json
    from ..data.stats import dataset_stats, plot_stats
    from ..errors import InputError

    if args.bins < 1:
        raise InputError(f"--bins must be at least 1, got {args.bins}")
    stats = dataset_stats(args.dataset, split=args.split, bins=args.bins)
    out = Path(args.out) if args.out else Path(args.dataset)
    name = f"stats-{args.split}" if args.split else "stats"
    jpath = write_report_json(out / f"{name}.json", stats)
    ppath = plot_stats(stats, out / f"{name}.png")
    if args.json:
        print(json.dumps(stats, indent=2))
    else:
        o = stats["objects"]
        per = ", ".join(f"{k} {v}" for k, v in o["per_class"].items())
        sz = ", ".join(f"{k} {v}" for k, v in stats["box_sizes"]["total"].items())
        print(f"{stats['images']} images, {o['total']} objects ({per}); sizes: {sz}")
        for k, h in stats["camera"].items():
            if h["count"]:
                print(f"  {k}: {h['min']:g} .. {h['max']:g} (median {h['median']:g}, "
                      f"{h['distinct']} distinct, {h['missing']} missing)")
            else:
                print(f"  {k}: no values ({h['missing']} missing)")
        print(f"wrote {jpath} and {ppath}")
    for problem in stats["problems"]:
        print(f"detector stats: error: {problem}", file=sys.stderr)
    return 2 if stats["problems"] else 0
