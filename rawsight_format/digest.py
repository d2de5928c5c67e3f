"""Digests of a dataset folder: one SHA-256 per item file and one of the whole dataset.

``manifest.json`` records them under ``digests`` (written by
:meth:`rawsight_format.folder.DatasetFolder.finalize`, the one writer)::

    "digests": {"algorithm": "sha256",
                "dataset": HEX,
                "items": {ID: {"raw": HEX, "rgb": HEX or null, "mask": HEX or null,
                               "annotation": HEX, "meta": HEX}},
                "index": {"coco.json": HEX, "splits/test.txt": HEX, ...}}

The dataset digest is the SHA-256 of the lines ``HEX  PATH\\n`` (what ``sha256sum``
prints) of every file the manifest covers (each item's files and the index files, not
``manifest.json`` itself), sorted by path, so that it can be recomputed without rawsight::

    cd DATASET && find raw rgb masks annotations meta splits coco.json -type f \\
        | LC_ALL=C sort | xargs sha256sum | sha256sum

(for a folder holding only the manifest's items). Two builds have the same digest exactly
when every one of those files has the same bytes.

>>> dataset_digest({"b.txt": "00", "a.txt": "11"}) == dataset_digest({"a.txt": "11", "b.txt": "00"})
True
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError
from .jsonio import read_json
from .schema import inside

ALGORITHM = "sha256"
#: The files of one item, in commit order, and the meta key that names each.
ITEM_FILES = {"raw": "raw_file", "rgb": "rgb_file", "mask": "mask_file",
              "annotation": "annotation_file", "meta": None}
CHUNK_BYTES = 1 << 20


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(CHUNK_BYTES), b""):
                h.update(block)
    except OSError as exc:
        raise InputError(f"{path}: cannot read the file to digest it ({exc.strerror or exc})") from None
    return h.hexdigest()


def item_paths(root: Path, item_id: str, meta: Mapping[str, Any]) -> dict[str, str | None]:
    """Relative paths of an item's files (:data:`ITEM_FILES`; None when it has none)."""
    out: dict[str, str | None] = {}
    for kind, key in ITEM_FILES.items():
        rel = f"meta/{item_id}.json" if key is None else meta.get(key)
        if kind == "raw" and rel is None:  # older writers: whichever raw file exists
            rel = next((f"raw/{item_id}{s}" for s in (".dng", ".npy")
                        if (root / f"raw/{item_id}{s}").is_file()), None)
        if kind == "annotation" and rel is None:
            rel = f"annotations/{item_id}.xml"
        if rel is not None:
            inside(root, rel, f"{root}/meta/{item_id}.json")  # never outside the folder
        out[kind] = rel
    return out


def dataset_digest(files: Mapping[str, str]) -> str:
    """The dataset digest of ``{relative path: file digest}`` (see the module docstring)."""
    listing = "".join(f"{files[p]}  {p}\n" for p in sorted(files))
    return hashlib.sha256(listing.encode("utf-8")).hexdigest()


def digest_record(root: str | os.PathLike, metas: Mapping[str, Mapping[str, Any]],
                  index_files: Sequence[str]) -> dict[str, Any]:
    """The manifest's ``digests`` record of a folder: ``metas`` maps each item id (in
    manifest order) to its committed meta record; ``index_files`` are relative paths."""
    root = Path(root)
    items: dict[str, dict[str, str | None]] = {}
    files: dict[str, str] = {}
    for item_id, meta in metas.items():
        rels = item_paths(root, item_id, meta)
        items[item_id] = {}
        for kind, rel in rels.items():
            items[item_id][kind] = None if rel is None else file_digest(root / rel)
            if rel is not None:
                files[rel] = items[item_id][kind]
    index = {rel: file_digest(root / rel) for rel in sorted(index_files)}
    files.update(index)
    return {"algorithm": ALGORITHM, "dataset": dataset_digest(files), "items": items,
            "index": index}


def index_files(root: str | os.PathLike, splits: Sequence[str]) -> list[str]:
    """The index files a manifest covers: ``coco.json`` and ``splits/NAME.txt``."""
    return ["coco.json", *(f"splits/{name}.txt" for name in splits)]


def folder_record(root: str | os.PathLike, ids: Sequence[str], splits: Sequence[str]
                  ) -> dict[str, Any]:
    """The ``digests`` record recomputed from a folder's files (its items ``ids``, its
    split names), to check against a manifest or another folder."""
    root = Path(root)
    metas = {}
    for item_id in ids:
        meta = read_json(root / "meta" / f"{item_id}.json", "meta file")
        if not isinstance(meta, dict):
            raise InputError(f"{root}/meta/{item_id}.json: a meta file must be a JSON object")
        metas[item_id] = meta
    return digest_record(root, metas, index_files(root, splits))


@dataclass
class Difference:
    """How two digest records differ: items only in one, items whose files differ
    (``{id: [kinds]}``), index files that differ."""

    only_a: list[str] = field(default_factory=list)
    only_b: list[str] = field(default_factory=list)
    items: dict[str, list[str]] = field(default_factory=dict)
    index: list[str] = field(default_factory=list)

    @property
    def same(self) -> bool:
        return not (self.only_a or self.only_b or self.items or self.index)


def compare_records(a: Mapping[str, Any], b: Mapping[str, Any]) -> Difference:
    """Which items and files differ between two ``digests`` records.

    >>> r1 = {"items": {"0": {"raw": "1", "meta": "2"}}, "index": {"coco.json": "3"}}
    >>> r2 = {"items": {"0": {"raw": "1", "meta": "9"}, "1": {}}, "index": {"coco.json": "3"}}
    >>> d = compare_records(r1, r2); (d.items, d.only_b, d.index, d.same)
    ({'0': ['meta']}, ['1'], [], False)
    """
    ia, ib = a.get("items", {}), b.get("items", {})
    diff = Difference(only_a=sorted(set(ia) - set(ib)), only_b=sorted(set(ib) - set(ia)))
    for item_id in sorted(set(ia) & set(ib)):
        kinds = [k for k in ITEM_FILES if ia[item_id].get(k) != ib[item_id].get(k)]
        if kinds:
            diff.items[item_id] = kinds
    xa, xb = a.get("index", {}), b.get("index", {})
    diff.index = sorted(p for p in set(xa) | set(xb) if xa.get(p) != xb.get(p))
    return diff


__all__ = ["ALGORITHM", "ITEM_FILES", "Difference", "compare_records", "dataset_digest",
           "digest_record", "file_digest", "folder_record", "index_files", "item_paths"]
