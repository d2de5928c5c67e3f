"""``manifest.json`` and ``splits/NAME.txt``: what a dataset holds and how it is split.

The manifest names the format and its version, the source, the ids (their order gives the
COCO image ids), counts, the split files (``"splits": {NAME: "splits/NAME.txt"}``), the
config and seed that made the data, the categories and the rawsight version.

A split file holds one id a line. Readers take a split from its file; datasets written
before the ``splits`` key was settled (``detector prepare`` listed the names under
``config.splits``) read the same way.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .atomic import atomic_write_bytes
from .errors import InputError
from .jsonio import read_json
from .schema import CATEGORIES, FORMAT, FORMAT_VERSION, READABLE_FORMAT_VERSIONS, check_id
from .version import rawsight_version

#: Share of the scenes in the ``test`` split.
TEST_FRACTION = 0.2


def split_ids(ids: Sequence[str], seed: int, test_fraction: float = TEST_FRACTION,
              groups: Sequence[str] | None = None) -> dict[str, list[str]]:
    """Seeded train/test split of ``ids`` (each list sorted); the one split rule.

    ``groups``: one key per id (e.g. the scene of each capture); the split is drawn over
    the distinct groups (sorted, so the order of ``ids`` does not matter) and every id
    follows its group, so nothing of one scene leaks between train and test. Without
    groups each id is its own group.

    >>> split_ids([f"{i:02d}" for i in range(10)], 0)["test"]
    ['00', '04']
    """
    if not 0.0 <= test_fraction < 1.0:
        raise InputError(f"test fraction must be in [0, 1), got {test_fraction}")
    ids = list(ids)
    if groups is None:
        groups = ids
    elif len(groups) != len(ids):
        raise InputError(f"split: need one group per item id ({len(groups)} for {len(ids)})")
    distinct = sorted(set(groups))
    rng = np.random.default_rng([int(seed), 8020])
    order = rng.permutation(len(distinct))
    n_test = int(round(test_fraction * len(distinct)))
    test_groups = {distinct[i] for i in order[:n_test]}
    return {"train": sorted(i for i, g in zip(ids, groups) if g not in test_groups),
            "test": sorted(i for i, g in zip(ids, groups) if g in test_groups)}


def build_manifest(ids: Sequence[str], *, source: str, config: Mapping[str, Any], seed: int,
                   splits: Mapping[str, Sequence[str]], per_category: Mapping[str, int],
                   version: str | None = None,
                   extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``manifest.json`` dict (``extra`` keys are added at the top level)."""
    manifest = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "source": source,
        "count": len(ids),
        "ids": list(ids),
        "counts": {"images": len(ids), "objects": int(sum(per_category.values())),
                   "per_category": {name: int(per_category.get(name, 0))
                                    for name in CATEGORIES.values()},
                   "splits": {name: len(members) for name, members in splits.items()}},
        "splits": {name: f"splits/{name}.txt" for name in splits},
        "config": dict(config),
        "seed": int(seed),
        "categories": {str(k): v for k, v in CATEGORIES.items()},
        "created_by": {"rawsight": version or rawsight_version()},
    }
    if extra:
        manifest.update(extra)
    return manifest


def read_manifest(root: str | os.PathLike) -> dict:
    """``manifest.json`` of a dataset folder, checked: format, version, ids, split names."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: no such dataset folder")
    path = root / "manifest.json"
    m = read_json(path, "dataset manifest")
    if not isinstance(m, dict):
        raise InputError(f"{path}: the manifest must be a JSON object")
    if m.get("format") != FORMAT:
        raise InputError(f"{path}: format is {m.get('format')!r}, expected {FORMAT!r}")
    if m.get("format_version") not in READABLE_FORMAT_VERSIONS:
        raise InputError(f"{path}: format_version {m.get('format_version')!r} is not supported "
                         f"(this reader knows versions "
                         f"{', '.join(map(str, READABLE_FORMAT_VERSIONS))})")
    ids = m.get("ids")
    if not isinstance(ids, list):
        raise InputError(f"{path}: 'ids' must be a list of item ids")
    for i in ids:
        check_id(i, str(path))
    if len(set(ids)) != len(ids):
        raise InputError(f"{path}: 'ids' holds duplicates")
    splits = m.get("splits")
    if splits is not None:
        if not isinstance(splits, dict):
            raise InputError(f"{path}: 'splits' must map split names to splits/NAME.txt")
        for name, rel in splits.items():
            check_id(name, f"{path}: split name")
            if rel != f"splits/{name}.txt":
                raise InputError(f"{path}: split {name!r} names {rel!r}, expected "
                                 f"'splits/{name}.txt'")
    return m


def read_id_list(path: str | os.PathLike, what: str = "split file") -> list[str]:
    """One id a line (blank lines and ``#`` comments ignored), each checked."""
    path = os.fspath(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc})") from None
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            out.append(check_id(line, path))
    return out


def write_id_list(path: str | os.PathLike, ids: Sequence[str]) -> Path:
    """Write one id a line, atomically."""
    return atomic_write_bytes(path, "".join(f"{check_id(i, os.fspath(path))}\n"
                                            for i in ids).encode("utf-8"))
