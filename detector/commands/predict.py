"""``detector predict --checkpoint FILE INPUT... --out DIR``: detections drawn on pictures."""

from __future__ import annotations

import argparse
import sys

from ..device import add_device_argument
from ..errors import InputError


def _crop(text: str) -> tuple[int, int, int, int]:
    try:
        vals = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected TOP,BOTTOM,LEFT,RIGHT") from None
    if len(vals) != 4 or min(vals) < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected 4 non-negative integers")
    return vals  # type: ignore[return-value]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "predict",
        help="detect objects in raw files or canonical datasets; PNG with boxes + JSON",
        description=(
            "Run a checkpoint on raw camera files (NEF, DNG, CR2, RW2, ...; down-sampled 10x "
            "like 'detector prepare', camera settings read from the file), canonical dataset "
            "folders ([KIND:]PATH[#SPLIT]) or, for rgb models, RGB images. A raw-cam model "
            "needs all four settings: those a file lacks come from --camera or, with "
            "--fill-policy median, from the checkpoint's training statistics, and each output "
            "says per setting which it was. Writes NAME.png "
            "(boxes, class names and scores on a display rendition) and NAME.json per image, "
            "and predictions.json, to --out. An input the model cannot read (a raw file for an "
            "RGB model) is an error; the other inputs still run."),
    )
    p.add_argument("--checkpoint", required=True, metavar="FILE", help="a .pt from detector train")
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="raw files or dataset folders")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--score-thresh", type=float, default=0.5,
                   help="keep detections scoring at least this (default 0.5)")
    p.add_argument("--factor", type=int, default=10,
                   help="raw files: down-sampling factor (default 10, as prepare; 1 = use the "
                        "mosaic as it is, for files already at the model's resolution)")
    p.add_argument("--crop", type=_crop, default=None, metavar="T,B,L,R",
                   help="raw files: photosites dropped before down-sampling (default the "
                        "paper's 6,6,16,18 when it fits the sensor, else a centred crop)")
    p.add_argument("--camera", default=None, metavar="KEY=VALUE,...",
                   help="camera settings for inputs without them (or to replace theirs): any "
                        "of iso, exposure_time_s, f_number, focal_length_mm, e.g. "
                        "iso=800,exposure_time_s=1/60,f_number=2.8,focal_length_mm=35")
    p.add_argument("--fill-policy", choices=("error", "median"), default="error",
                   help="a setting neither the input nor --camera gives: error (default) or "
                        "median (the checkpoint's training statistics)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_device_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..checkpoint import load_checkpoint, model_from_checkpoint
    from ..data.camera import parse_camera_option
    from ..device import resolve_device
    from ..engine.predict import predict_inputs

    if args.factor < 1 or (args.factor > 1 and args.factor % 2):
        raise InputError(f"--factor must be 1 or an even integer, got {args.factor}")
    camera = parse_camera_option(args.camera)
    device = resolve_device(args.device)
    ckpt = load_checkpoint(args.checkpoint)
    model = model_from_checkpoint(ckpt, device=device)
    report = predict_inputs(model, args.inputs, args.out, factor=args.factor, crop=args.crop,
                            score_thresh=args.score_thresh, device=device,
                            checkpoint=str(args.checkpoint), progress=not args.quiet,
                            camera=camera, fill_policy=args.fill_policy)
    for w in report["written"]:
        print(f"{w['source']}: {w['detections']} detections -> {w['png']}")
    for msg in report["failed"].values():
        print(f"detector predict: error: {msg}", file=sys.stderr)
    print(f"detector predict: {len(report['written'])} pictures in {args.out}"
          + (f", {len(report['failed'])} inputs failed" if report["failed"] else ""))
    return 2 if report["failed"] else 0
