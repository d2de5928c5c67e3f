"""``detector inspect FILE... [--json]``: camera metadata of raw files."""

from __future__ import annotations

import argparse
import json
import sys

from rawsight_format.rawmeta import read_raw_metadata

TABLE_COLUMNS = (
    ("file", 28), ("make", 10), ("model", 22), ("iso", 6), ("exposure", 10),
    ("f/", 5), ("focal mm", 8), ("cfa", 5), ("black", 6), ("white", 6), ("size", 11),
    ("decodable", 9),
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "inspect",
        help="camera metadata (ISO, exposure, F-number, focal length, CFA, levels) of raw files",
        description=(
            "Print the camera metadata of raw files LibRaw knows (DNG, NEF, CR2, RW2, ...). "
            "Files LibRaw cannot decode fall back to their EXIF tags. A file that fails gets "
            "one sentence naming it on stderr, and the others are still reported; what LibRaw "
            "itself prints is summarised per file. Exit code 0 when every file gave its "
            "camera settings, 2 when any failed. A decodable file without camera settings "
            "(raw video frames, industrial cameras) is listed too: detector predict takes "
            "them with --camera or --fill-policy median. --json also gives the crop and "
            "model-input size detector predict would use at its default --factor 10 (a "
            "mosaic with no margin that does not start on red loses a row or column at each "
            "side)."
        ),
    )
    p.add_argument("files", nargs="+", metavar="FILE", help="raw files")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per file")
    p.set_defaults(func=run)


def _fmt_exposure(t: float | None) -> str:
    if t is None:
        return "-"
    if t < 1:
        return f"1/{1 / t:.4g} s"
    return f"{t:.4g} s"


def _fmt(v, spec: str = "") -> str:
    if v is None:
        return "-"
    return format(v, spec) if spec else str(v)


def predict_crop(meta, factor: int = 10) -> dict | None:
    """The crop (top, bottom, left, right photosites) and the model-input ``[H, W]`` that
    ``detector predict --factor FACTOR`` takes on a file, or None when it has no known
    size or CFA pattern."""
    from ..data.bayer import PAPER_CROP, PATTERNS, fit_crop, rggb_crop

    if not (meta.width and meta.height) or meta.cfa_pattern not in PATTERNS:
        return None
    crop = rggb_crop(meta.cfa_pattern, fit_crop((meta.height, meta.width), factor, PAPER_CROP,
                                                meta.cfa_pattern))
    return {"factor": factor, "crop": list(crop),
            "size": [(meta.height - crop[0] - crop[1]) // factor,
                     (meta.width - crop[2] - crop[3]) // factor]}


def _missing_camera_only(r) -> bool:
    return bool(r.error) and r.decodable and all(v is None for v in r.camera().values())


def run(args: argparse.Namespace) -> int:
    results = [read_raw_metadata(f) for f in args.files]
    failed = [r for r in results if r.error]
    if args.json:
        json.dump([dict(r.to_dict(), predict=predict_crop(r)) for r in results], sys.stdout,
                  indent=2)
        sys.stdout.write("\n")
    else:
        header = "  ".join(name.ljust(w) for name, w in TABLE_COLUMNS)
        print(header)
        print("-" * len(header))
        for r in results:
            if r.error and all(v is None for v in r.camera().values()) and not r.decodable:
                continue
            size = f"{r.width}x{r.height}" if r.width else "-"
            cells = [
                r.path[-28:], _fmt(r.make), _fmt(r.model), _fmt(r.iso, "g"),
                _fmt_exposure(r.exposure_time_s), _fmt(r.f_number, "g"),
                _fmt(r.focal_length_mm, "g"), _fmt(r.cfa_pattern), _fmt(r.black_level, "g"),
                _fmt(r.white_level, "g"), size, "yes" if r.decodable else "no",
            ]
            print("  ".join(str(c)[:w].ljust(w) for c, (_, w) in zip(cells, TABLE_COLUMNS)))
    for r in results:
        if _missing_camera_only(r):
            print(f"detector inspect: error: {r.error} (detector predict takes them with "
                  "--camera iso=...,exposure_time_s=...,f_number=...,focal_length_mm=... or "
                  "--fill-policy median)", file=sys.stderr)
        elif r.error:
            print(f"detector inspect: error: {r.error}", file=sys.stderr)
        elif r.libraw_messages:
            print(f"detector inspect: warning: {r.path}: {r.libraw_messages}", file=sys.stderr)
    return 2 if failed else 0
