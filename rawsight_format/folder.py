"""One canonical dataset folder: item paths, the commit order, the index files.

Layout (``docs/dataset-format.md``): ``raw/ID.dng`` or ``raw/ID.npy``, ``rgb/ID.png``,
``masks/ID.png`` (optional instance ids, :mod:`rawsight_format.masks`),
``annotations/ID.xml``, ``meta/ID.json``, ``coco.json``, ``splits/NAME.txt``,
``manifest.json``.

Atomicity. Every file is written under a temporary name and renamed into place
(:mod:`rawsight_format.atomic`). :meth:`DatasetFolder.commit_item` writes all of one item's
files under temporary names first and renames them only when the whole item is written, in
a fixed order, raw, rgb, mask, annotation, then ``meta/ID.json``; when a write fails (a full
disk) its temporaries are removed and no file of it appears under its final name (a failure
between the renames removes the item's files). An item counts as present only when its meta file exists
(and every file it names), so raw and labels of one item appear together or not at all for
every reader that goes by the meta files or by ``manifest.json`` (written last, after all
items). :meth:`DatasetFolder.remove_partial` deletes the files of an uncommitted item and
:meth:`DatasetFolder.clean_temporaries` the temporaries a killed run left behind.

Every file is a deterministic function of its inputs (sorted JSON keys, no timestamps), so
the same item written twice gives the same bytes.
"""

from __future__ import annotations

import io
import math
import os
import shutil
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import atomic
from .camera import CAMERA_KEYS
from .coco import coco_dataset
from .digest import digest_record, index_files
from .errors import InputError
from .jsonio import json_bytes, read_json, write_json
from .manifest import build_manifest, split_ids, write_id_list
from .masks import object_rle, read_mask
from .schema import CATEGORIES, check_id, inside
from .voc import VocAnnotation, read_voc, voc_xml

SUBDIRS = ("raw", "rgb", "masks", "annotations", "meta", "splits")
INDEX_FILES = ("coco.json", "manifest.json")
RAW_SUFFIXES = (".dng", ".npy")

#: Writes an item's raw file to the path it is given, atomically (e.g. ``synth.sensor.dng.write_dng``).
RawWriter = Callable[[Path], Any]


def png_bytes(rgb: np.ndarray) -> bytes:
    """``H x W x 3`` uint8 -> PNG bytes (Pillow, level 6, no time chunk: deterministic)."""
    from PIL import Image

    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise InputError(f"an RGB rendition must be H x W x 3 uint8, got {rgb.shape} {rgb.dtype}")
    buf = io.BytesIO()
    Image.fromarray(rgb, mode="RGB").save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def npy_bytes(array: np.ndarray) -> bytes:
    """A ``raw/ID.npy`` file's bytes (no pickles)."""
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array), allow_pickle=False)
    return buf.getvalue()


def _finite_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_meta(meta: Any, item_id: str, where: str) -> dict:
    """The format's rules for one ``meta/ID.json`` record; :class:`InputError` naming ``where``."""
    if not isinstance(meta, dict):
        raise InputError(f"{where}: a meta file must be a JSON object")
    if meta.get("id") != item_id:
        raise InputError(f"{where}: 'id' is {meta.get('id')!r}, expected {item_id!r}")
    for key in ("width", "height"):
        v = meta.get(key)
        if not (isinstance(v, int) and not isinstance(v, bool) and v > 0 and v % 2 == 0):
            raise InputError(f"{where}: {key} is {v!r}; need a positive even integer")
    if meta.get("cfa_pattern") != "RGGB":
        raise InputError(f"{where}: cfa_pattern is {meta.get('cfa_pattern')!r}; canonical "
                         "mosaics are RGGB")
    black, white = meta.get("black_level"), meta.get("white_level")
    if not (_finite_number(black) and _finite_number(white) and white > 0 and white > black):
        raise InputError(f"{where}: black_level {black!r} / white_level {white!r}; need finite "
                         "numbers with white above black")
    if not isinstance(meta.get("camera"), dict):
        raise InputError(f"{where}: 'camera' must be an object with {', '.join(CAMERA_KEYS)}")
    return meta


def item_files(root: Path, meta: Mapping[str, Any], item_id: str, where: str
               ) -> tuple[Path, Path | None]:
    """``(raw path, rgb path or None)`` of a checked meta record, inside ``root``.

    A meta without ``raw_file`` (older writers) means whichever of ``raw/ID.dng`` /
    ``raw/ID.npy`` exists.
    """
    raw_rel = meta.get("raw_file") or next(
        (f"raw/{item_id}{s}" for s in RAW_SUFFIXES if (root / f"raw/{item_id}{s}").exists()),
        f"raw/{item_id}.dng")
    raw_path = inside(root, raw_rel, where)
    if raw_path.suffix.lower() not in RAW_SUFFIXES:
        raise InputError(f"{where}: raw_file {raw_rel!r} is neither .dng nor .npy")
    rgb_rel = meta.get("rgb_file")
    return raw_path, (inside(root, rgb_rel, where) if rgb_rel is not None else None)


def mask_path(root: Path, meta: Mapping[str, Any], where: str) -> Path | None:
    """The item's ``masks/ID.png`` inside ``root``, or None when it has no mask (older
    datasets, prepared real data)."""
    rel = meta.get("mask_file")
    return inside(Path(root), rel, where) if rel is not None else None


def item_segmentations(root: Path, meta: Mapping[str, Any], where: str) -> list | None:
    """COCO RLE of each object of ``meta["objects"]`` (in order) from the item's mask, or
    None when the item has no mask or its objects carry no ids."""
    path = mask_path(root, meta, where)
    objects = meta.get("objects")
    if path is None or not isinstance(objects, list) or not all(
            isinstance(o, dict) and isinstance(o.get("id"), int) for o in objects):
        return None
    mask = read_mask(path, meta["width"], meta["height"])
    return [object_rle(mask, o["id"]) for o in objects]


def read_item_meta(root: str | os.PathLike, item_id: str) -> tuple[dict, Path, Path | None]:
    """``meta/ID.json`` of one item, checked, with its raw and rgb paths (the reader's view)."""
    root = Path(root)
    path = root / "meta" / f"{check_id(item_id, str(root))}.json"
    meta = check_meta(read_json(path, "meta file"), item_id, str(path))
    raw_path, rgb_path = item_files(root, meta, item_id, str(path))
    return meta, raw_path, rgb_path


class DatasetFolder:
    """Writes the items and index files of one canonical dataset folder.

    ``raw_suffix``: ``.dng`` (``synth``) or ``.npy`` (``detector prepare``).
    """

    def __init__(self, root: str | os.PathLike, raw_suffix: str = ".dng"):
        if raw_suffix not in RAW_SUFFIXES:
            raise InputError(f"raw files are {' or '.join(RAW_SUFFIXES)}, not {raw_suffix!r}")
        self.root = Path(root)
        self.raw_suffix = raw_suffix

    def paths(self, item_id: str) -> dict[str, Path]:
        check_id(item_id, str(self.root))
        return {
            "raw": self.root / "raw" / f"{item_id}{self.raw_suffix}",
            "rgb": self.root / "rgb" / f"{item_id}.png",
            "mask": self.root / "masks" / f"{item_id}.png",
            "annotation": self.root / "annotations" / f"{item_id}.xml",
            "meta": self.root / "meta" / f"{item_id}.json",
        }

    def make_dirs(self) -> None:
        for d in SUBDIRS:
            (self.root / d).mkdir(parents=True, exist_ok=True)

    # -- one item -----------------------------------------------------------------------
    def commit_item(self, item_id: str, *, meta: Mapping[str, Any], annotation: VocAnnotation,
                    raw: bytes | RawWriter, rgb_png: bytes | None = None,
                    mask_png: bytes | None = None) -> dict[str, Any]:
        """Write one item: raw, rgb, mask (or remove stale ones), annotation, then ``meta``.

        ``meta`` holds the item's keys (``width``, ``height``, ``cfa_pattern``, levels,
        ``camera``, ``source``, ...); ``id``, ``raw_file``, ``rgb_file``, ``mask_file``
        (only when there is a mask) and ``annotation_file`` are filled in here. ``mask_png``:
        :func:`rawsight_format.masks.mask_png_bytes` of the instance ids. ``raw``: the file's bytes, or a function
        that writes it atomically to the path it is given. Everything is checked and encoded
        before the first file is written. Returns the meta record written.
        """
        p = self.paths(item_id)
        record = dict(meta)
        record.update({
            "id": item_id,
            "raw_file": f"raw/{item_id}{self.raw_suffix}",
            "rgb_file": f"rgb/{item_id}.png" if rgb_png is not None else None,
            "annotation_file": f"annotations/{item_id}.xml",
        })
        if mask_png is not None:
            record["mask_file"] = f"masks/{item_id}.png"
        check_meta(record, item_id, f"{item_id}: meta")
        if (annotation.width, annotation.height) != (record["width"], record["height"]):
            raise InputError(f"{item_id}: the annotation's {annotation.width} x "
                             f"{annotation.height} differs from the mosaic's "
                             f"{record['width']} x {record['height']}")
        meta_data = json_bytes(record)  # fails before any file is written if not JSON-able
        xml = voc_xml(annotation)
        self.make_dirs()
        files: list[tuple[str, bytes | RawWriter]] = [("raw", raw)]
        files += [(key, data) for key, data in (("rgb", rgb_png), ("mask", mask_png))
                  if data is not None]
        files += [("annotation", xml), ("meta", meta_data)]  # meta last: the commit
        staged = self._stage_files(p, files)
        for key, data in (("rgb", rgb_png), ("mask", mask_png)):
            if data is None and p[key].exists():
                p[key].unlink()
        try:
            for key, tmp in staged:
                os.replace(tmp, p[key])
        except BaseException:
            for _, tmp in staged:
                tmp.unlink(missing_ok=True)
            self.remove_partial(item_id)
            raise
        return record

    @staticmethod
    def _stage_files(paths: Mapping[str, Path], files: Sequence[tuple[str, Any]]
                     ) -> list[tuple[str, Path]]:
        """Write each ``(key, bytes or RawWriter)`` to a temporary beside ``paths[key]``;
        on any failure remove every temporary written so far and re-raise."""
        staged: list[tuple[str, Path]] = []
        try:
            for key, data in files:
                tmp = atomic.temporary_path(paths[key])
                staged.append((key, tmp))
                if isinstance(data, bytes):
                    with open(tmp, "xb") as fh:
                        fh.write(data)
                else:
                    data(tmp)
        except BaseException:
            for _, tmp in staged:
                tmp.unlink(missing_ok=True)
            raise
        return staged

    def read_meta(self, item_id: str) -> dict[str, Any] | None:
        """The committed meta of an item, or None when the item is absent or incomplete."""
        p = self.paths(item_id)
        try:
            meta = read_json(p["meta"], "meta file")
        except InputError:
            return None
        if not isinstance(meta, dict) or meta.get("id") != item_id:
            return None
        if not p["annotation"].is_file():
            return None
        for key in ("raw_file", "rgb_file", "mask_file"):
            rel = meta.get(key)
            if rel is None:
                continue
            try:
                if not inside(self.root, rel, str(p["meta"])).is_file():
                    return None
            except InputError:
                return None
        return meta

    def is_complete(self, item_id: str) -> bool:
        return self.read_meta(item_id) is not None

    def remove_partial(self, item_id: str) -> list[Path]:
        """Delete whatever files an uncommitted item left; returns what was removed."""
        removed = []
        for path in self.paths(item_id).values():
            if path.exists():
                path.unlink()
                removed.append(path)
        return removed

    def clean_temporaries(self) -> list[Path]:
        """Delete the temporaries an interrupted run left behind."""
        return atomic.remove_temporaries([self.root, *(self.root / s for s in SUBDIRS)])

    def remove_all(self) -> None:
        """Delete every file this format puts in the folder (``--force``); nothing else."""
        for d in SUBDIRS:
            if (self.root / d).is_dir():
                shutil.rmtree(self.root / d)
        for name in INDEX_FILES:
            if (self.root / name).exists():
                (self.root / name).unlink()
        self.clean_temporaries()

    # -- the index files --------------------------------------------------------------
    def finalize(self, ids: Sequence[str], *, config: Mapping[str, Any], seed: int,
                 source: str = "synth", splits: Mapping[str, Sequence[str]] | None = None,
                 groups: Sequence[str] | None = None, version: str | None = None,
                 extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Write ``coco.json``, ``splits/`` and (last) ``manifest.json`` for ``ids``.

        ``splits``: ``{name: ids}``; by default the seeded 80/20 :func:`split_ids` of
        ``ids`` (over ``groups`` when given: one key per id, e.g. its scene). Every item
        must be committed; its annotation is read back, so ``coco.json`` always agrees
        with ``annotations/``.
        """
        annotations, file_names, segmentations, metas = {}, {}, {}, {}
        for item_id in ids:
            meta = self.read_meta(item_id)
            if meta is None:
                raise InputError(f"{self.root}: item {item_id} is missing or incomplete")
            metas[item_id] = meta
            annotations[item_id] = read_voc(self.paths(item_id)["annotation"])
            file_names[item_id] = meta.get("rgb_file") or meta["raw_file"]
            segmentations[item_id] = item_segmentations(self.root, meta, f"{item_id}: meta")
        if splits is None:
            splits = split_ids(ids, seed, groups=groups)
        coco = coco_dataset(ids, annotations, file_names, segmentations)
        per_category = {name: 0 for name in CATEGORIES.values()}
        for ann in coco["annotations"]:
            per_category[CATEGORIES[ann["category_id"]]] += 1
        write_json(self.root / "coco.json", coco)
        for name, members in splits.items():
            write_id_list(self.root / "splits" / f"{check_id(name, 'split name')}.txt", members)
        digests = digest_record(self.root, metas, index_files(self.root, list(splits)))
        manifest = build_manifest(ids, source=source, config=config, seed=seed, splits=splits,
                                  per_category=per_category, version=version,
                                  extra={**(extra or {}), "digests": digests})
        write_json(self.root / "manifest.json", manifest)
        return manifest
