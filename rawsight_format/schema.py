"""Format name and version, object classes, item ids and paths inside a dataset folder."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from .errors import InputError

FORMAT = "rawsight-dataset"
#: Version of the canonical format written here. 2 added the optional instance masks
#: (``masks/ID.png``, ``mask_file`` in meta, COCO ``segmentation``).
FORMAT_VERSION = 2
#: The versions readers accept (a version-1 dataset is a version-2 one without masks).
READABLE_FORMAT_VERSIONS = (1, 2)

#: Stable category ids (0 is background in the models).
CATEGORIES: dict[int, str] = {1: "car", 2: "person", 3: "bicycle"}
CATEGORY_IDS: dict[str, int] = {v: k for k, v in CATEGORIES.items()}
#: COCO ``supercategory`` of each class.
SUPERCATEGORIES: dict[str, str] = {"car": "vehicle", "person": "person", "bicycle": "vehicle"}

#: An item id (also a split name): ``[A-Za-z0-9_.-]+``, never ``.`` or ``..``.
ID_RE = re.compile(r"[A-Za-z0-9_.-]+")


def check_id(item_id: Any, where: str = "dataset") -> str:
    """``item_id`` if it is a valid id, else :class:`InputError` naming ``where``.

    >>> check_id("2014_000001")
    '2014_000001'
    >>> check_id("../etc")
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: dataset: id '../etc' must match [A-Za-z0-9_.-]+ (no path separators)
    """
    if not isinstance(item_id, str) or not ID_RE.fullmatch(item_id) or set(item_id) == {"."}:
        raise InputError(f"{where}: id {item_id!r} must match [A-Za-z0-9_.-]+ "
                         "(no path separators)")
    return item_id


def inside(root: Path, relative: Any, where: str) -> Path:
    """``root / relative`` when it stays inside ``root``, else :class:`InputError`.

    >>> inside(Path("d"), "raw/a.dng", "meta").as_posix()
    'd/raw/a.dng'
    >>> inside(Path("d"), "../a.dng", "meta")
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: meta: file path '../a.dng' leaves the dataset folder
    """
    if not isinstance(relative, str) or not relative or "\x00" in relative:
        raise InputError(f"{where}: file path {relative!r} is not a relative path")
    rel = Path(relative)
    if rel.is_absolute() or ".." in rel.parts:
        raise InputError(f"{where}: file path {relative!r} leaves the dataset folder")
    full = root / rel
    try:
        full.resolve().relative_to(root.resolve())
    except ValueError:
        raise InputError(f"{where}: file path {relative!r} leaves the dataset folder") from None
    return full
