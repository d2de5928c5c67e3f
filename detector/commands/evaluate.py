"""``detector evaluate --checkpoint FILE --data SPEC``: COCO mAP overall, per class, per bin."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..device import add_device_argument


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate",
        help="COCO mAP@0.5, @0.75, @[.5:.95] overall, per class and per camera-parameter bin",
        description=(
            "Run a checkpoint over a canonical dataset and score it with pycocotools: "
            "mAP@0.5, mAP@0.75 and mAP@[.5:.95] overall, per class, and for bins of each "
            "camera setting (ISO, exposure time, F-number, focal length). Writes metrics.json "
            "and precision_recall.png to --out (default: next to the checkpoint, "
            "eval-DATASET/)."),
    )
    p.add_argument("--checkpoint", required=True, metavar="FILE", help="a .pt from detector train")
    p.add_argument("--data", required=True, nargs="+", metavar="SPEC",
                   help="dataset(s): [KIND:]PATH[#SPLIT], e.g. datasets/demo#test")
    p.add_argument("--out", default=None, metavar="DIR", help="where metrics.json and the plot go")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--bins", nargs="+", default=None, metavar="KEY=EDGES",
                   help="bin edges per setting, e.g. iso=400,1600 exposure_time_s=0.002,0.008 "
                        "(defaults: iso 400,1600; exposure 1/500,1/125,1/30 s; f/4,8; 24,50 mm)")
    p.add_argument("--batch", type=int, default=4, help="images per forward (default 4)")
    p.add_argument("--workers", type=int, default=0, help="data loader workers (default 0)")
    p.add_argument("--camera", default=None, metavar="KEY=VALUE,...",
                   help="camera settings that replace the items' own for every item (any of "
                        "iso, exposure_time_s, f_number, focal_length_mm; '1/60' works)")
    p.add_argument("--fill-policy", choices=("error", "median"), default="error",
                   help="missing camera settings: error (default) or median (the checkpoint's "
                        "training statistics; the data's median for models without them)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_device_argument(p)
    p.set_defaults(func=run)


def default_out_dir(checkpoint: str, specs: list[str]) -> Path:
    from ..data.spec import parse_data_spec

    s = parse_data_spec(specs[0])
    name = Path(s.path).name + (f"-{s.split}" if s.split else "")
    return Path(checkpoint).resolve().parent / f"eval-{name}"


def run(args: argparse.Namespace) -> int:
    from ..checkpoint import load_checkpoint, model_from_checkpoint
    from ..data.camera import count_sources, parse_camera_option
    from ..data.spec import build_dataset
    from ..engine.predict import model_camera_fill
    from ..device import resolve_device
    from ..engine.evaluate import evaluate_model, format_metrics, parse_bins

    bins = parse_bins(args.bins)
    camera = parse_camera_option(args.camera)
    device = resolve_device(args.device)
    ckpt = load_checkpoint(args.checkpoint)
    model = model_from_checkpoint(ckpt, device=device)
    fill, fill_record = model_camera_fill(model, args.fill_policy)
    dataset, _, mix = build_dataset(args.data, model.representation,
                                    fill_policy=args.fill_policy, camera_fill=fill,
                                    camera_given=camera)
    sources = count_sources(dataset.camera_sources)
    if fill_record is None and args.fill_policy == "median":
        fill_record = {"policy": "median", "values": [d.camera_fill for d in dataset.datasets],
                       "from": "the evaluated data's median"}
    out = Path(args.out) if args.out else default_out_dir(args.checkpoint, args.data)
    extra = {"checkpoint": str(args.checkpoint), "model": model.kind,
             "representation": model.representation, "backbone": model.config["backbone"],
             "epoch": ckpt.get("epoch"), "data": [str(s) for s in args.data], "mix": mix,
             "camera_source": sources, "camera_given": camera or None,
             "camera_fill": fill_record if any("fill" in v for v in sources.values()) else None}
    metrics = evaluate_model(model, dataset, out_dir=out, device=device, batch_size=args.batch,
                             workers=args.workers, bins=bins, progress=not args.quiet,
                             extra=extra)
    if args.json:
        json.dump(metrics, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(f"{model.kind} ({model.config['backbone']}, {model.representation}) on "
              f"{', '.join(args.data)}: {metrics['overall']['images']} images")
        if any(set(v) != {"file"} for v in sources.values()):
            print("camera settings: " + "; ".join(
                f"{k} " + ", ".join(f"{n} from {src}" for src, n in sorted(v.items()))
                for k, v in sources.items()))
        print(format_metrics(metrics))
        print(f"wrote {metrics['files']['metrics']} and {metrics['files']['precision_recall']}")
    return 0
