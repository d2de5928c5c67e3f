"""``detector view DATASET [--predictions RUN_OR_JSON] --out DIR``: a static page to look at."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "view",
        help="a static HTML page of a dataset's images, boxes and (optionally) detections",
        description=(
            "Write DIR/index.html, one self-contained page (inline CSS and script, no server, "
            "no network; open it in a browser), with images/ and thumbs/ beside it: a grid of "
            "the dataset's images with their ground-truth boxes (difficult boxes dashed grey) "
            "and, with --predictions, the detections coloured as true positive, false "
            "positive and missed at IoU 0.5 (pycocotools' matching, as in detector "
            "evaluate); filters by split, class, ISO, exposure time, F-number, focal length, "
            "lighting and 'has errors'; a click shows the image at full size with its boxes, "
            "scores, camera settings and meta. With predictions, per-class AP and the "
            "precision-recall curve head the page."),
    )
    p.add_argument("dataset", metavar="DATASET",
                   help="a canonical dataset folder, optionally PATH#SPLIT for one split")
    p.add_argument("--predictions", default=None, metavar="RUN_OR_JSON",
                   help="detector predict output: its folder, its predictions.json, one "
                        "NAME.json, or a run folder holding predictions/ (and eval/)")
    p.add_argument("--metrics", default=None, metavar="FILE",
                   help="detector evaluate's metrics.json (or its folder) for the AP table "
                        "and its precision_recall.png (default: RUN/eval/ when --predictions "
                        "is a run folder; else AP of the predict files' detections)")
    p.add_argument("--out", required=True, metavar="DIR", help="where index.html goes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..view.page import write_view

    path, sep, split = args.dataset.rpartition("#")
    if not sep:
        path, split = split, ""
    if args.metrics is not None and args.predictions is None:
        raise InputError("--metrics needs --predictions (the detections it scored)")
    report = write_view(path, args.out, predictions=args.predictions, metrics=args.metrics,
                        split=split or None, progress=not args.quiet)
    for msg in report["problems"]:
        print(f"detector view: warning: {msg}", file=sys.stderr)
    print(f"detector view: {report['items']} images"
          + (f", {report['with_predictions']} with predictions" if args.predictions else "")
          + (f", {len(report['problems'])} problems" if report["problems"] else "")
          + f" -> {report['index']}")
    return 2 if report["problems"] else 0
