"""PASCAL RAW -> canonical dataset (``detector prepare pascalraw``).

Input (the distribution; other layouts through ``raw_dir`` / ``annotations_dir`` /
``jpg_dir``)::

    ROOT/original/raw/2014_NNNNNN.nef     Nikon D3200 NEFs, 12-bit RGGB, ~4012 x 6034
    ROOT/annotations/2014_NNNNNN.xml      VOC XML at 600 x 400, 1-based inclusive boxes
    ROOT/original/jpg/2014_NNNNNN.jpg     the camera's processed JPGs (optional)
    ROOT/ImageSets/Main/{train,val,...}.txt   the distribution's own lists (optional)

Output: a canonical dataset (``docs/dataset-format.md``), one item per NEF:
``raw/ID.npy`` (the paper's 400 x 600 Bayer-preserving down-sample, float32 DN above
black; ``meta`` black_level 0, white_level = file white - black), ``annotations/ID.xml``
(same boxes, size set to the mosaic's; scaled if the XML's size differs from it),
``rgb/ID.png`` (the JPG resized to the mosaic's size, not rotated), ``meta/ID.json`` (the
four camera settings via :mod:`rawsight_format.rawmeta`), then ``coco.json``, ``manifest.json``,
``splits/train.txt`` + ``splits/test.txt`` (80/20, seeded), ``splits/imagesets_NAME.txt``
and ``prepare-report.json``. Every dataset file is written through
:class:`rawsight_format.folder.DatasetFolder`, the format's one writer.

Per item, ``meta/ID.json`` is written last: an item whose meta exists with the same
settings and source files (name, size, mtime) is reused, so an interrupted run resumes.
A bad item (undecodable or missing NEF, unparsable XML, unknown class, box outside the
image) is reported and skipped; the others go on.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from rawsight_format.folder import DatasetFolder, npy_bytes, png_bytes
from rawsight_format.jsonio import write_report_json
from rawsight_format.manifest import read_manifest, split_ids
from rawsight_format.rawmeta import describe_exception
from rawsight_format.schema import ID_RE
from rawsight_format.version import rawsight_version
from rawsight_format.voc import VocAnnotation, VocObject, read_voc

from ..errors import InputError
from .bayer import PAPER_CROP

RAW_EXTENSIONS = (".nef", ".nrw", ".dng", ".cr2", ".cr3", ".arw", ".rw2", ".orf", ".raf", ".pef")
JPG_EXTENSIONS = (".jpg", ".jpeg", ".png")
REPORT_NAME = "prepare-report.json"


@dataclass
class PascalRawLayout:
    """Where the parts of a PASCAL RAW tree are."""

    root: Path
    raw_dir: Path
    annotations_dir: Path
    jpg_dir: Path | None = None
    imagesets_dir: Path | None = None

    def to_dict(self) -> dict:
        return {k: (str(v) if v is not None else None) for k, v in self.__dict__.items()}


def _first_dir(root: Path, candidates: Iterable[str]) -> Path | None:
    for c in candidates:
        p = root / c
        if p.is_dir():
            return p
    return None


def find_layout(root: str | os.PathLike, *, raw_dir: str | os.PathLike | None = None,
                annotations_dir: str | os.PathLike | None = None,
                jpg_dir: str | os.PathLike | None = None) -> PascalRawLayout:
    """Locate NEFs, annotations, JPGs and ImageSets under ``root`` (explicit dirs win).

    Relative ``raw_dir`` / ``annotations_dir`` / ``jpg_dir`` are taken relative to ``root``.
    """
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: no such PASCAL RAW folder")

    def explicit(p, what):
        p = Path(p)
        p = p if p.is_absolute() else root / p
        if not p.is_dir():
            raise InputError(f"{p}: no such {what} folder")
        return p

    raw = explicit(raw_dir, "raw") if raw_dir is not None else _first_dir(
        root, ("original/raw", "raw", "original/nef", "nef", "NEF"))
    if raw is None:
        raise InputError(f"{root}: no raw folder found (looked for original/raw and raw); "
                         "give --raw-dir")
    ann = explicit(annotations_dir, "annotations") if annotations_dir is not None else _first_dir(
        root, ("annotations", "Annotations", "original/annotations", "original/Annotations"))
    if ann is None:
        raise InputError(f"{root}: no annotations folder found (looked for annotations and "
                         "Annotations); give --annotations-dir")
    jpg = explicit(jpg_dir, "JPG") if jpg_dir is not None else _first_dir(
        root, ("original/jpg", "jpg", "original/JPEGImages", "JPEGImages", "original/jpeg",
               "jpeg"))
    sets = _first_dir(root, ("ImageSets/Main", "original/ImageSets/Main"))
    if sets is None and (ann.parent / "ImageSets" / "Main").is_dir():
        sets = ann.parent / "ImageSets" / "Main"
    return PascalRawLayout(root, raw, ann, jpg, sets)


def _files_by_stem(folder: Path | None, extensions: Sequence[str]) -> dict[str, list[Path]]:
    out: dict[str, list[Path]] = {}
    if folder is None:
        return out
    for p in sorted(folder.iterdir()):
        if p.is_file() and p.suffix.lower() in extensions and not p.name.startswith("."):
            out.setdefault(p.stem, []).append(p)
    return out


def _stat(p: Path | None) -> dict | None:
    if p is None:
        return None
    st = p.stat()
    return {"name": p.name, "bytes": st.st_size, "mtime_ns": st.st_mtime_ns}


# -- one item ----------------------------------------------------------------------------

def _rgb_png(jpg: Path, width: int, height: int) -> tuple[bytes | None, str | None]:
    """The JPG resized to ``width x height`` as PNG bytes, or a warning why not."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(jpg) as im:
            im.draft("RGB", (width, height))  # JPEG: decode at 1/2, 1/4 or 1/8 directly
            w0, h0 = im.size
            if (w0 > h0) != (width > height) or abs(w0 / h0 - width / height) > 0.05 * width / height:
                return None, (f"{jpg}: {w0} x {h0} does not match the raw's {width} x {height} "
                              "aspect (not rotated: raw data stays in sensor orientation); "
                              "no RGB rendition written")
            rgb = np.asarray(im.convert("RGB").resize((width, height), Image.Resampling.LANCZOS))
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        return None, f"{jpg}: cannot be read as an image ({exc}); no RGB rendition written"
    return png_bytes(rgb), None


def _convert_annotation(ann: VocAnnotation, item_id: str, width: int, height: int,
                        where: str) -> VocAnnotation:
    if (ann.width > ann.height) != (width > height) and ann.width != ann.height:
        raise InputError(f"{where}: annotated size {ann.width} x {ann.height} is rotated with "
                         f"respect to the raw mosaic's {width} x {height}")
    sx, sy = width / ann.width, height / ann.height
    objects = []
    for o in ann.objects:
        x1, y1, x2, y2 = o.box
        box = (x1 * sx, y1 * sy, x2 * sx, y2 * sy) if (sx, sy) != (1.0, 1.0) else o.box
        objects.append(VocObject(o.name, tuple(float(v) for v in box), o.difficult,
                                 o.truncated, o.occluded, o.pose))
    return VocAnnotation(filename=f"{item_id}.png", width=width, height=height, depth=3,
                         objects=objects, folder="pascalraw")


def prepare_item(task: dict) -> dict:
    """Prepare one PASCAL RAW image; never raises for bad input (returns a status dict).

    ``task``: ``id``, ``raw`` (path or None), ``xml`` (path or None), ``jpg`` (path or
    None), ``out``, ``factor``, ``crop``, ``fingerprint``. Returns ``{"id", "status":
    "prepared"|"reused"|"skipped", "file", "problem", "warnings"}``.
    """
    from .rawio import downsample_raw_file

    item_id, out = task["id"], Path(task["out"])
    result: dict[str, Any] = {"id": item_id, "status": "skipped", "file": None, "problem": None,
                              "warnings": []}
    raw_path = Path(task["raw"]) if task.get("raw") else None
    xml_path = Path(task["xml"]) if task.get("xml") else None
    jpg_path = Path(task["jpg"]) if task.get("jpg") else None
    try:
        if raw_path is None:
            result["file"] = str(xml_path)
            raise InputError(f"{item_id}: no raw file (NEF) for this annotation")
        if xml_path is None:
            result["file"] = str(raw_path)
            raise InputError(f"{raw_path}: no annotation file for this raw file")
        folder = DatasetFolder(out, raw_suffix=".npy")
        old = folder.read_meta(item_id)  # None unless committed with all its files
        if old is not None and old.get("prepare") == task["fingerprint"]:
            result["status"] = "reused"
            return result
        result["file"] = str(xml_path)
        ann = read_voc(xml_path)  # parse, classes, boxes inside <size>
        result["file"] = str(raw_path)
        img = downsample_raw_file(raw_path, factor=task["factor"], crop=task["crop"])
        H, W = img.mosaic.shape
        if not np.isfinite(img.mosaic).all():
            raise InputError(f"{raw_path}: the decoded mosaic holds non-finite values")
        result["file"] = str(xml_path)
        canon = _convert_annotation(ann, item_id, W, H, str(xml_path))
        result["file"] = str(raw_path)
        if img.libraw_messages:
            result["warnings"].append(f"{raw_path}: {img.libraw_messages}")
        missing = [k for k, v in img.camera.items() if v is None]
        if missing:
            result["warnings"].append(f"{raw_path}: no {', '.join(missing)} in the file; "
                                      "recorded as null")
        png = None
        if jpg_path is not None:
            png, warn = _rgb_png(jpg_path, W, H)
            if warn:
                result["warnings"].append(warn)
        meta = {
            "source": "pascalraw",
            "width": int(W), "height": int(H),
            "cfa_pattern": "RGGB",
            "black_level": 0.0,
            "white_level": float(img.white_level),
            "camera": dict(img.camera),
            "raw_source": {
                "file": raw_path.name, "make": img.make, "model": img.model,
                "cfa_pattern": img.source_cfa_pattern,
                "shape": list(img.source_shape or ()),
                "black_level": img.black_level,
                "black_level_per_site": list(img.black_level_per_site),
                "white_level": img.file_white_level,
                "factor": img.factor, "crop": list(img.crop or ()),
            },
            "annotation_source": {"file": xml_path.name, "width": ann.width,
                                  "height": ann.height},
            "prepare": task["fingerprint"],
            "software": {"rawsight": rawsight_version()},
        }
        # Everything checked: write raw, rgb, annotation, then meta (it marks the item done).
        folder.commit_item(item_id, meta=meta, annotation=canon,
                           raw=npy_bytes(img.mosaic.astype(np.float32)), rgb_png=png)
        result["status"] = "prepared"
    except InputError as exc:
        result["problem"] = str(exc)
    except Exception as exc:  # noqa: BLE001 - disk full, out of memory, a decoder's bug ...
        result["problem"] = (f"{result['file'] or item_id}: cannot be prepared "
                             f"({describe_exception(exc)})")
    return result


# -- the whole tree ------------------------------------------------------------------------

def _imagesets(folder: Path | None, done: set[str]) -> tuple[dict[str, list[str]], list[str]]:
    """Class-agnostic ImageSets/Main lists, restricted to prepared ids; problems found."""
    lists: dict[str, list[str]] = {}
    problems: list[str] = []
    if folder is None:
        return lists, problems
    for p in sorted(folder.glob("*.txt")):
        if not ID_RE.fullmatch(p.stem):
            continue
        ids, bad = [], 0
        try:
            lines = p.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            problems.append(f"{p}: cannot be read ({exc})")
            continue
        tokens = [ln.split() for ln in lines if ln.strip()]
        if any(len(t) != 1 for t in tokens):
            continue  # a per-class list ("id  1" / "id -1"): not a split
        for (tok,) in tokens:
            if tok in done:
                ids.append(tok)
            else:
                bad += 1
        if bad:
            problems.append(f"{p}: {bad} ids not in the prepared dataset were left out")
        lists[p.stem] = ids
    return lists, problems


def prepare_pascalraw(root: str | os.PathLike, out: str | os.PathLike, *,
                      raw_dir: str | os.PathLike | None = None,
                      annotations_dir: str | os.PathLike | None = None,
                      jpg_dir: str | os.PathLike | None = None,
                      workers: int = 1, split_seed: int = 0, test_fraction: float = 0.2,
                      factor: int = 10, crop: Sequence[int] = PAPER_CROP,
                      progress: bool = True) -> dict:
    """Convert a PASCAL RAW tree into a canonical dataset at ``out``; return the report.

    The report (also written to ``out/prepare-report.json``) lists ``skipped`` items with
    the file and the problem, ``warnings``, and ``counts`` (found, prepared, reused,
    skipped). Raises :class:`InputError` only when nothing can be done (no such folder,
    ``out`` holds another kind of dataset, bad settings).
    """
    from rawsight_format.progress import progress_bar

    from .bayer import check_crop, check_factor

    try:
        factor = check_factor(factor)
        crop = check_crop(crop)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    if not 0.0 <= test_fraction < 1.0:
        raise InputError(f"test fraction must be in [0, 1), got {test_fraction}")
    layout = find_layout(root, raw_dir=raw_dir, annotations_dir=annotations_dir, jpg_dir=jpg_dir)
    out = Path(out)
    if (out / "manifest.json").exists():
        old = read_manifest(out)
        if old.get("source") != "pascalraw":
            raise InputError(f"{out}: holds a {old.get('source')!r} dataset, not PASCAL RAW; "
                             "choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()

    raws = _files_by_stem(layout.raw_dir, RAW_EXTENSIONS)
    xmls = _files_by_stem(layout.annotations_dir, (".xml",))
    jpgs = _files_by_stem(layout.jpg_dir, JPG_EXTENSIONS)
    stems = sorted(set(raws) | set(xmls))
    skipped: list[dict] = []
    tasks = []
    candidates = []
    settings = {"factor": factor, "crop": list(crop)}
    for stem in stems:
        files = raws.get(stem, []) + xmls.get(stem, [])
        if not ID_RE.fullmatch(stem) or set(stem) == {"."}:
            skipped.append({"id": stem, "file": str(files[0]),
                            "problem": f"{files[0]}: name {stem!r} is not a valid id "
                                       "([A-Za-z0-9_.-]+)"})
            continue
        candidates.append(stem)
        if len(raws.get(stem, [])) > 1:
            names = ", ".join(p.name for p in raws[stem])
            skipped.append({"id": stem, "file": str(raws[stem][0]),
                            "problem": f"{layout.raw_dir}: several raw files for {stem}: {names}"})
            continue
        raw = raws.get(stem, [None])[0]
        xml = xmls.get(stem, [None])[0]
        jpg = jpgs.get(stem, [None])[0]
        fingerprint = dict(settings, raw=_stat(raw), xml=_stat(xml), jpg=_stat(jpg))
        tasks.append({"id": stem, "raw": str(raw) if raw else None,
                      "xml": str(xml) if xml else None, "jpg": str(jpg) if jpg else None,
                      "out": str(out), "factor": factor, "crop": list(crop),
                      "fingerprint": fingerprint})
    if not candidates:
        raise InputError(f"{layout.raw_dir}: no raw files ({', '.join(RAW_EXTENSIONS)}) and "
                         f"{layout.annotations_dir}: no annotations found")

    results: list[dict] = []
    bar = progress_bar(total=len(tasks), desc="prepare pascalraw", unit="img",
                       disable=not progress, dynamic_ncols=True)
    try:
        if workers == 1 or len(tasks) <= 1:
            for t in tasks:
                results.append(prepare_item(t))
                bar.update(1)
        else:
            import multiprocessing

            ctx = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=ctx) as ex:
                futures = [ex.submit(prepare_item, t) for t in tasks]
                for f in as_completed(futures):
                    results.append(f.result())
                    bar.update(1)
    finally:
        bar.close()
    results.sort(key=lambda r: r["id"])

    warnings = [w for r in results for w in r["warnings"]]
    for r in results:
        if r["status"] == "skipped":
            skipped.append({"id": r["id"], "file": r["file"], "problem": r["problem"]})
    done = [r["id"] for r in results if r["status"] in ("prepared", "reused")]

    # Dataset-level files from the items on disk (prepared now or before).
    folder = DatasetFolder(out, raw_suffix=".npy")
    for item_id in list(done):
        xml = out / "annotations" / f"{item_id}.xml"
        try:
            if folder.read_meta(item_id) is None:
                raise InputError(f"{out / 'meta' / f'{item_id}.json'}: the item is incomplete")
            read_voc(xml)
        except InputError as exc:
            skipped.append({"id": item_id, "file": str(xml), "problem": str(exc)})
            done.remove(item_id)
    # The split is drawn over every id found (bad ones included): fixing a bad file later
    # does not move the others between train and test.
    drawn = split_ids(candidates, split_seed, test_fraction)
    done_set = set(done)
    splits = {name: [i for i in members if i in done_set] for name, members in drawn.items()}
    sets, set_problems = _imagesets(layout.imagesets_dir, done_set)
    splits.update({f"imagesets_{name}": ids for name, ids in sets.items()})
    warnings.extend(set_problems)
    config = {"root": str(layout.root), "layout": layout.to_dict(), "factor": factor,
              "crop": list(crop), "split_seed": split_seed, "test_fraction": test_fraction}
    folder.finalize(done, config=config, seed=split_seed, source="pascalraw", splits=splits)
    skipped.sort(key=lambda s: s["id"])
    report = {
        "root": str(layout.root), "out": str(out), "layout": layout.to_dict(),
        "settings": dict(settings, split_seed=split_seed, test_fraction=test_fraction,
                         workers=workers),
        "counts": {"found": len(stems),
                   "prepared": sum(r["status"] == "prepared" for r in results),
                   "reused": sum(r["status"] == "reused" for r in results),
                   "skipped": len(skipped), "in_dataset": len(done),
                   "train": len(splits["train"]), "test": len(splits["test"])},
        "skipped": skipped, "warnings": warnings,
        "seconds": round(time.time() - started, 3),
    }
    write_report_json(out / REPORT_NAME, report)
    return report
