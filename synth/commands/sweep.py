"""``synth sweep``: the same scenes under each value of one camera setting."""

from __future__ import annotations

import argparse
import sys

from rawsight_format.camera import CAMERA_KEYS

from .generate import add_common_arguments, build_job_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="the same N scenes under each value of iso / exposure_time_s / f_number / "
             "focal_length_mm, one dataset per value",
        description="One canonical dataset per value in OUT/<param>=<value>/ with the same "
                    "item ids. ISO and exposure sweeps render each scene once and apply the "
                    "sensor model per value; F-number and focal-length sweeps re-render.",
    )
    p.add_argument("--param", required=True,
                   choices=CAMERA_KEYS)
    p.add_argument("--values", required=True,
                   help="comma-separated values, e.g. 100,400,1600 or 1/1000,1/100")
    p.add_argument("--scenes", type=int, required=True, help="number of scenes")
    p.add_argument("--pair", action="store_true",
                   help="move exposure time and ISO together at constant brightness "
                        "(with --param iso or exposure_time_s)")
    p.add_argument("--rerender", action="store_true",
                   help="exposure sweeps: re-render per value so motion blur follows the time")
    p.add_argument("--base-iso", type=float, default=None,
                   help="ISO of the settings not swept (default: the profile's base ISO)")
    p.add_argument("--base-exposure-time-s", type=float, default=None,
                   help="exposure time of the settings not swept (default: the scene's)")
    p.add_argument("--base-f-number", type=float, default=None,
                   help="F-number of the settings not swept (default: the scene's)")
    add_common_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..dataset.folder_guard import guarded_sweep
    from ..dataset.sweep import SweepSpec, parse_values

    spec = SweepSpec(param=args.param, values=parse_values(args.values, args.param),
                     pair=args.pair, rerender=args.rerender, base_iso=args.base_iso,
                     base_exposure_time_s=args.base_exposure_time_s,
                     base_f_number=args.base_f_number)
    job = build_job_from_args(args)
    report = guarded_sweep(job, spec, args.out, args.scenes, workers=args.workers,
                           ray_address=args.ray, force=args.force, progress=not args.quiet)
    print(f"synth sweep: {args.out}: {len(report['datasets'])} datasets "
          f"({', '.join(report['datasets'])}), {args.scenes} scenes, "
          f"{report['renders']} renders this run")
    if report["failed"]:
        for iid, why in report["failed"].items():
            print(f"  {iid}: {why}", file=sys.stderr)
        print("rerun the same command to retry the failed scenes", file=sys.stderr)
        return 1
    return 0
