"""The canonical dataset writer (``docs/dataset-format.md``, format version 1).

A dataset folder holds ``raw/ID.dng``, ``rgb/ID.png``, ``annotations/ID.xml`` (PASCAL VOC,
PASCAL RAW's conventions: 1-based inclusive pixel indices, ``<filename>ID.png``),
``meta/ID.json``, ``coco.json``, ``manifest.json`` and ``splits/{train,test}.txt``.

Atomicity. Every file is written under a temporary name (``.NAME.XXXX.tmp``) in its
folder and renamed into place (``os.replace``). One item's files are committed in a fixed
order, ``meta/ID.json`` last: an item counts as present only when its meta file exists
(and every file it names), so raw and labels of one item appear together or not at all
for every reader that goes by the meta files or by ``manifest.json`` (written last, after
all items). :meth:`DatasetWriter.remove_partial` deletes the files of an uncommitted item
and :meth:`DatasetWriter.clean_temporaries` the temporaries a killed run left behind.

Every file is a deterministic function of its inputs (sorted JSON keys, no timestamps), so
the same item written twice gives the same bytes.

Boxes inside rawsight are ``[x1, y1, x2, y2]`` in continuous pixel coordinates with
exclusive ``x2, y2`` (torchvision's format). VOC stores ``xmin = x1 + 1, ymin = y1 + 1,
xmax = x2, ymax = y2``; COCO stores ``[x1, y1, x2 - x1, y2 - y1]``.

>>> voc_box([0, 0, 10, 5])
(1, 1, 10, 5)
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence
from xml.sax.saxutils import escape

import numpy as np

from .errors import InputError

FORMAT = "rawsight-dataset"
FORMAT_VERSION = 1
#: Stable category ids of the canonical format (``detector.data.CATEGORIES``).
CATEGORIES: dict[int, str] = {1: "car", 2: "person", 3: "bicycle"}
CATEGORY_IDS: dict[str, int] = {v: k for k, v in CATEGORIES.items()}
SUPERCATEGORIES = {"car": "vehicle", "person": "person", "bicycle": "vehicle"}
ID_RE = re.compile(r"^[A-Za-z0-9_.-]+$")
#: A renderer's occlusion fraction above which VOC's ``occluded`` flag is set.
OCCLUDED_FRACTION = 0.25
SUBDIRS = ("raw", "rgb", "annotations", "meta", "splits")
TEST_FRACTION = 0.2


def check_id(item_id: str) -> str:
    """An item id that can never escape its folder (``[A-Za-z0-9_.-]+``, not ``.``/``..``)."""
    if not isinstance(item_id, str) or not ID_RE.match(item_id) or item_id in (".", ".."):
        raise InputError(f"invalid item id {item_id!r}: ids match [A-Za-z0-9_.-]+")
    return item_id


# --------------------------------------------------------------------------- atomic files


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder + rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def json_bytes(obj: Any) -> bytes:
    """Deterministic JSON (sorted keys, 1-space indent, trailing newline)."""
    return (json.dumps(obj, indent=1, sort_keys=True, allow_nan=False, default=_json_default)
            + "\n").encode()


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (Path,)):
        return str(o)
    if isinstance(o, (set, frozenset)):
        return sorted(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    return atomic_write_bytes(path, json_bytes(obj))


def png_bytes(rgb: np.ndarray) -> bytes:
    """``H x W x 3`` uint8 -> PNG bytes (Pillow, deterministic: no time chunk)."""
    from PIL import Image

    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise InputError(f"an RGB rendition must be H x W x 3 uint8, got {rgb.shape} {rgb.dtype}")
    buf = io.BytesIO()
    Image.fromarray(rgb, mode="RGB").save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


# --------------------------------------------------------------------------- labels


def _int_box(box: Sequence[float]) -> tuple[int, int, int, int]:
    """Snap an internal box to the pixel grid (outwards), x2/y2 exclusive."""
    x1, y1, x2, y2 = (float(v) for v in box)
    if not all(math.isfinite(v) for v in (x1, y1, x2, y2)):
        raise InputError(f"box {list(box)} holds NaN or infinite values")
    return int(math.floor(x1)), int(math.floor(y1)), int(math.ceil(x2)), int(math.ceil(y2))


def voc_box(box: Sequence[float]) -> tuple[int, int, int, int]:
    """Internal ``[x1, y1, x2, y2]`` (x2, y2 exclusive) -> VOC 1-based inclusive indices."""
    x1, y1, x2, y2 = _int_box(box)
    return x1 + 1, y1 + 1, x2, y2


def normalise_object(obj: Mapping[str, Any], width: int, height: int, where: str) -> dict[str, Any]:
    """One renderer label -> the object record stored in ``meta/ID.json``.

    Input keys (``synth.render`` contract): ``id``, ``class``, ``box`` ``[x1, y1, x2, y2]``
    (pixel edges, x2/y2 exclusive), ``visible_pixels``, ``truncated``, ``occlusion``,
    ``difficult``. The box is snapped outwards to whole pixels and clipped to the image.
    """
    cls = obj.get("class")
    if cls not in CATEGORY_IDS:
        raise InputError(f"{where}: unknown object class {cls!r}; known: {', '.join(CATEGORY_IDS)}")
    box = obj.get("box")
    if not isinstance(box, (list, tuple)) or len(box) != 4:
        raise InputError(f"{where}: object box must be [x1, y1, x2, y2], got {box!r}")
    x1, y1, x2, y2 = _int_box(box)
    x1, y1 = max(0, x1), max(0, y1)
    x2, y2 = min(width, x2), min(height, y2)
    if x2 <= x1 or y2 <= y1:
        raise InputError(f"{where}: object box {list(box)} is empty inside the {width} x {height} image")
    occ = obj.get("occlusion", 0.0)
    occ_f = float(occ) if not isinstance(occ, bool) else (1.0 if occ else 0.0)
    out = {
        "id": int(obj.get("id", 0)),
        "class": cls,
        "category_id": CATEGORY_IDS[cls],
        "box": [x1, y1, x2, y2],
        "visible_pixels": int(obj.get("visible_pixels", 0)),
        "truncated": bool(obj.get("truncated", False)),
        "occlusion": round(occ_f, 6),
        "occluded": bool(occ) if isinstance(occ, bool) else occ_f > OCCLUDED_FRACTION,
        "difficult": bool(obj.get("difficult", False)),
    }
    return out


def voc_xml(item_id: str, width: int, height: int, objects: Iterable[Mapping[str, Any]],
            *, database: str = "rawsight synthetic") -> str:
    """PASCAL VOC XML of one item, PASCAL RAW's conventions (objects as normalised)."""
    check_id(item_id)
    lines = [
        "<annotation>",
        "\t<folder>rawsight</folder>",
        f"\t<filename>{escape(item_id)}.png</filename>",
        "\t<source>",
        f"\t\t<database>{escape(database)}</database>",
        "\t\t<annotation>rawsight synth</annotation>",
        "\t\t<image>rawsight synth (Mitsuba 3 + sensor model)</image>",
        "\t</source>",
        "\t<size>",
        f"\t\t<width>{int(width)}</width>",
        f"\t\t<height>{int(height)}</height>",
        "\t\t<depth>3</depth>",
        "\t</size>",
        "\t<segmented>0</segmented>",
    ]
    for obj in objects:
        xmin, ymin, xmax, ymax = voc_box(obj["box"])
        lines += [
            "\t<object>",
            f"\t\t<name>{escape(obj['class'])}</name>",
            "\t\t<pose>Unspecified</pose>",
            f"\t\t<truncated>{int(bool(obj['truncated']))}</truncated>",
            f"\t\t<occluded>{int(bool(obj['occluded']))}</occluded>",
            f"\t\t<difficult>{int(bool(obj['difficult']))}</difficult>",
            "\t\t<bndbox>",
            f"\t\t\t<xmin>{xmin}</xmin>",
            f"\t\t\t<ymin>{ymin}</ymin>",
            f"\t\t\t<xmax>{xmax}</xmax>",
            f"\t\t\t<ymax>{ymax}</ymax>",
            "\t\t</bndbox>",
            "\t</object>",
        ]
    lines.append("</annotation>")
    return "\n".join(lines) + "\n"


def coco_dataset(ids: Sequence[str], metas: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """COCO detection dict of all items (image ids: 1-based position in ``ids``)."""
    images, annotations = [], []
    ann_id = 1
    for image_id, (item_id, meta) in enumerate(zip(ids, metas), start=1):
        images.append({
            "id": image_id,
            "file_name": meta.get("rgb_file") or meta["raw_file"],
            "width": int(meta["width"]),
            "height": int(meta["height"]),
            "rawsight_id": item_id,
        })
        for obj in meta.get("objects", []):
            x1, y1, x2, y2 = obj["box"]
            w, h = x2 - x1, y2 - y1
            ann = {
                "id": ann_id,
                "image_id": image_id,
                "category_id": CATEGORY_IDS[obj["class"]],
                "bbox": [float(x1), float(y1), float(w), float(h)],
                "area": float(w * h),
                "iscrowd": 1 if obj.get("difficult") else 0,
                "truncated": int(bool(obj.get("truncated"))),
                "occluded": int(bool(obj.get("occluded"))),
            }
            if obj.get("difficult"):
                ann["ignore"] = 1
            annotations.append(ann)
            ann_id += 1
    categories = [{"id": cid, "name": name, "supercategory": SUPERCATEGORIES[name]}
                  for cid, name in sorted(CATEGORIES.items())]
    return {
        "info": {"description": "rawsight canonical dataset", "version": str(FORMAT_VERSION)},
        "licenses": [],
        "images": images,
        "annotations": annotations,
        "categories": categories,
    }


def split_ids(ids: Sequence[str], seed: int, test_fraction: float = TEST_FRACTION
              ) -> dict[str, list[str]]:
    """Seeded 80/20 train/test split; each list sorted.

    >>> split_ids([f"{i:02d}" for i in range(10)], 0)["test"].__len__()
    2
    """
    ids = list(ids)
    rng = np.random.default_rng([int(seed), 8020])
    order = rng.permutation(len(ids))
    n_test = int(round(test_fraction * len(ids)))
    test = sorted(ids[i] for i in order[:n_test])
    train = sorted(ids[i] for i in order[n_test:])
    return {"train": train, "test": test}


# --------------------------------------------------------------------------- the writer


class DatasetWriter:
    """Writes items and the index files of one canonical dataset folder."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    def paths(self, item_id: str) -> dict[str, Path]:
        check_id(item_id)
        return {
            "raw": self.root / "raw" / f"{item_id}.dng",
            "rgb": self.root / "rgb" / f"{item_id}.png",
            "annotation": self.root / "annotations" / f"{item_id}.xml",
            "meta": self.root / "meta" / f"{item_id}.json",
        }

    def make_dirs(self) -> None:
        for d in SUBDIRS:
            (self.root / d).mkdir(parents=True, exist_ok=True)

    # -- one item -------------------------------------------------------------------
    def write_item(self, item_id: str, *, mosaic: np.ndarray, cfa_pattern: str,
                   black_level: int, white_level: int, camera: Mapping[str, float],
                   objects: Sequence[Mapping[str, Any]], meta: Mapping[str, Any],
                   rgb: np.ndarray | None = None, make: str = "rawsight",
                   model: str = "synthetic", color_matrix: Sequence[float] | None = None,
                   as_shot_neutral: Sequence[float] = (1.0, 1.0, 1.0),
                   unique_camera_model: str | None = None,
                   noise_profile: Sequence[float] | None = None) -> dict[str, Any]:
        """Write one item: DNG, PNG, VOC XML, then (commit) ``meta/ID.json``.

        ``mosaic``: ``H x W`` uint16 RGGB DN (black level included). ``objects``: renderer
        labels (see :func:`normalise_object`). ``meta``: extra keys for the meta file
        (scene, sensor, seed, software, ...); the format's own keys are filled in here.
        Returns the meta dict written.
        """
        from .dng import write_dng

        p = self.paths(item_id)
        mosaic = np.asarray(mosaic)
        if mosaic.ndim != 2:
            raise InputError(f"{item_id}: mosaic must be H x W, got {mosaic.shape}")
        if cfa_pattern != "RGGB":
            raise InputError(f"{item_id}: canonical datasets are RGGB, got {cfa_pattern}")
        h, w = mosaic.shape
        objs = [normalise_object(o, w, h, f"{item_id}") for o in objects]
        record = dict(meta)
        record.update({
            "id": item_id,
            "source": record.get("source", "synth"),
            "raw_file": f"raw/{item_id}.dng",
            "rgb_file": f"rgb/{item_id}.png" if rgb is not None else None,
            "annotation_file": f"annotations/{item_id}.xml",
            "width": int(w), "height": int(h),
            "cfa_pattern": cfa_pattern,
            "black_level": float(black_level), "white_level": float(white_level),
            "camera": {k: float(camera[k]) for k in
                       ("iso", "exposure_time_s", "f_number", "focal_length_mm")},
            "objects": objs,
        })
        meta_data = json_bytes(record)  # fails before any file is written if not JSON-able
        xml = voc_xml(item_id, w, h, objs).encode()
        png = png_bytes(rgb) if rgb is not None else None
        if rgb is not None and np.asarray(rgb).shape[:2] != (h, w):
            raise InputError(f"{item_id}: the RGB rendition must match the mosaic's {h} x {w}")
        self.make_dirs()
        cam = record["camera"]
        write_dng(p["raw"], mosaic, cfa_pattern=cfa_pattern, black_level=int(black_level),
                  white_level=int(white_level), iso=cam["iso"],
                  exposure_time_s=cam["exposure_time_s"], f_number=cam["f_number"],
                  focal_length_mm=cam["focal_length_mm"], make=make, model=model,
                  color_matrix=color_matrix, as_shot_neutral=as_shot_neutral,
                  unique_camera_model=unique_camera_model, noise_profile=noise_profile)
        if png is not None:
            atomic_write_bytes(p["rgb"], png)
        atomic_write_bytes(p["annotation"], xml)
        atomic_write_bytes(p["meta"], meta_data)  # the commit
        return record

    def read_meta(self, item_id: str) -> dict[str, Any] | None:
        """The committed meta of an item, or None when the item is absent or incomplete."""
        p = self.paths(item_id)
        try:
            meta = json.loads(p["meta"].read_text())
        except (OSError, ValueError):
            return None
        if not isinstance(meta, dict) or meta.get("id") != item_id:
            return None
        for key in ("raw_file", "rgb_file", "annotation_file"):
            rel = meta.get(key)
            if rel is None:
                continue
            if not isinstance(rel, str) or not (self.root / rel).is_file():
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
        """Delete the ``.NAME.XXXX.tmp`` files an interrupted run left behind."""
        removed = []
        for d in (self.root, *(self.root / s for s in SUBDIRS)):
            if not d.is_dir():
                continue
            for path in d.iterdir():
                if path.name.startswith(".") and path.name.endswith(".tmp") and path.is_file():
                    path.unlink()
                    removed.append(path)
        return removed

    def remove_all(self) -> None:
        """Delete every file this format puts in the folder (``--force``); nothing else."""
        for d in SUBDIRS:
            if (self.root / d).is_dir():
                shutil.rmtree(self.root / d)
        for name in ("coco.json", "manifest.json"):
            if (self.root / name).exists():
                (self.root / name).unlink()
        self.clean_temporaries()

    # -- the index files ----------------------------------------------------------------
    def finalize(self, ids: Sequence[str], *, config: Mapping[str, Any], seed: int,
                 source: str = "synth", version: str | None = None,
                 extra: Mapping[str, Any] | None = None,
                 groups: Sequence[str] | None = None) -> dict[str, Any]:
        """Write ``coco.json``, ``splits/`` and (last) ``manifest.json`` for ``ids``.

        ``groups``: one key per id (the scene of each capture); the split is drawn over the
        distinct groups and every id follows its group, so nothing of one scene leaks
        between train and test. Without groups (or one id per group) the split is the same.
        """
        metas = []
        for item_id in ids:
            meta = self.read_meta(item_id)
            if meta is None:
                raise InputError(f"{self.root}: item {item_id} is missing or incomplete")
            metas.append(meta)
        coco = coco_dataset(ids, metas)
        splits = split_ids(ids, seed)
        if groups is not None:
            if len(groups) != len(ids):
                raise InputError(f"{self.root}: need one group per item id")
            by_group = split_ids(list(dict.fromkeys(groups)), seed)
            test = set(by_group["test"])
            splits = {"train": sorted(i for i, g in zip(ids, groups) if g not in test),
                      "test": sorted(i for i, g in zip(ids, groups) if g in test)}
        per_class = {name: 0 for name in CATEGORIES.values()}
        for ann in coco["annotations"]:
            per_class[CATEGORIES[ann["category_id"]]] += 1
        manifest = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "source": source,
            "count": len(ids),
            "ids": list(ids),
            "counts": {"images": len(ids), "objects": len(coco["annotations"]),
                       "per_category": per_class,
                       "splits": {k: len(v) for k, v in splits.items()}},
            "splits": {k: f"splits/{k}.txt" for k in splits},
            "config": dict(config),
            "seed": int(seed),
            "categories": {str(k): v for k, v in CATEGORIES.items()},
            "created_by": {"rawsight": version or rawsight_version()},
        }
        if extra:
            manifest.update(extra)
        atomic_write_json(self.root / "coco.json", coco)
        for name, members in splits.items():
            atomic_write_bytes(self.root / "splits" / f"{name}.txt",
                               "".join(f"{i}\n" for i in members).encode())
        atomic_write_json(self.root / "manifest.json", manifest)
        return manifest


def rawsight_version() -> str:
    try:
        from importlib.metadata import version

        return version("rawsight")
    except Exception:  # not installed (running from a checkout)
        return "0.1.0"
