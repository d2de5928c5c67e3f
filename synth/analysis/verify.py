"""``synth verify``: is a build the same as another, or as a published digest?

Recomputes the SHA-256 of every file of a dataset folder that its ``manifest.json`` covers
(:mod:`rawsight_format.digest`) and compares:

- with the digests the manifest recorded when it was written (files changed since);
- with another folder (``synth verify A B``): which items differ and how; for a raw file
  the largest difference in DN (stored value / the meta's ``raw_storage.dn_scale``) and
  the number of sites that differ, for the others which files;
- with a dataset digest (``synth verify A --digest HEX``, e.g. ``datasets/README.md``'s).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rawsight_format.digest import Difference, compare_records, folder_record
from rawsight_format.jsonio import read_json
from rawsight_format.manifest import read_manifest

from ..errors import InputError


@dataclass
class Build:
    """One dataset folder: its ids, its recorded and its recomputed digests."""

    root: Path
    ids: list[str]
    recorded: dict[str, Any] | None
    actual: dict[str, Any]
    changed: Difference | None = None  # recorded vs actual (None: nothing recorded)


def read_build(root) -> Build:
    root = Path(root)
    manifest = read_manifest(root)
    splits = list((manifest.get("splits") or {}).keys())
    ids = list(manifest["ids"])
    for item_id in ids:
        if not (root / "meta" / f"{item_id}.json").is_file():
            raise InputError(f"{root}: item {item_id} of manifest.json has no meta file")
    actual = folder_record(root, ids, splits)
    recorded = manifest.get("digests")
    if recorded is not None and not isinstance(recorded, dict):
        raise InputError(f"{root}/manifest.json: 'digests' must be an object")
    changed = compare_records(recorded, actual) if recorded else None
    return Build(root, ids, recorded, actual, changed)


def read_raw_dn(root: Path, item_id: str) -> np.ndarray:
    """An item's raw sites in DN (stored value / ``raw_storage.dn_scale``), float64."""
    meta = read_json(root / "meta" / f"{item_id}.json", "meta file")
    rel = meta.get("raw_file") or f"raw/{item_id}.dng"
    path = root / rel
    scale = float((meta.get("raw_storage") or {}).get("dn_scale", 1.0))
    try:
        if path.suffix == ".npy":
            values = np.load(path, allow_pickle=False)
        else:
            import rawpy

            with rawpy.imread(str(path)) as raw:
                values = raw.raw_image_visible.copy()
    except Exception as exc:  # rawpy's LibRawError, OSError, ValueError of a bad file
        raise InputError(f"{path}: cannot read the raw file ({exc})") from None
    return np.asarray(values, np.float64) / scale


@dataclass
class RawDifference:
    max_dn: float
    sites: int
    total: int


def raw_difference(a: Path, b: Path, item_id: str) -> RawDifference:
    """Largest DN difference and differing sites of one item's raw files in two folders."""
    x, y = read_raw_dn(a, item_id), read_raw_dn(b, item_id)
    if x.shape != y.shape:
        return RawDifference(float("inf"), int(max(x.size, y.size)), int(max(x.size, y.size)))
    d = np.abs(x - y)
    return RawDifference(float(d.max(initial=0.0)), int((d > 0).sum()), int(d.size))


@dataclass
class Report:
    lines: list[str] = field(default_factory=list)
    same: bool = True


def describe_changes(build: Build, report: Report) -> None:
    name = build.root
    if build.recorded is None:
        report.lines.append(f"{name}: its manifest records no digests (written before they "
                            "were); compared by the files as they are")
        return
    changed = build.changed
    if changed.same and build.recorded.get("dataset") == build.actual["dataset"]:
        report.lines.append(f"{name}: every file matches the digests its manifest recorded")
        return
    report.same = False
    for item_id, kinds in changed.items.items():
        report.lines.append(f"{name}: {item_id}: {', '.join(kinds)} changed since the "
                            "manifest was written")
    for rel in changed.index:
        report.lines.append(f"{name}: {rel} changed since the manifest was written")


def verify(a, b=None, digest: str | None = None) -> Report:
    """Compare folder ``a`` with its manifest, with folder ``b`` and / or with ``digest``."""
    report = Report()
    build_a = read_build(a)
    report.lines.append(f"{build_a.root}: dataset digest {build_a.actual['dataset']} "
                        f"({len(build_a.ids)} items)")
    describe_changes(build_a, report)
    if digest is not None:
        ok = build_a.actual["dataset"] == digest.strip().lower()
        report.same &= ok
        report.lines.append(f"{build_a.root}: {'matches' if ok else 'DIFFERS from'} the digest "
                            f"{digest.strip()}")
    if b is not None:
        build_b = read_build(b)
        report.lines.append(f"{build_b.root}: dataset digest {build_b.actual['dataset']} "
                            f"({len(build_b.ids)} items)")
        describe_changes(build_b, report)
        compare_builds(build_a, build_b, report)
    return report


def compare_builds(a: Build, b: Build, report: Report) -> None:
    diff = compare_records(a.actual, b.actual)
    if diff.same:
        report.lines.append("same bytes: every item and index file is identical")
        return
    report.same = False
    n = len(set(a.ids) | set(b.ids))
    report.lines.append(f"{len(diff.items)} of {n} items differ"
                        + (f"; only in A: {len(diff.only_a)}" if diff.only_a else "")
                        + (f"; only in B: {len(diff.only_b)}" if diff.only_b else ""))
    for item_id, kinds in diff.items.items():
        text = f"  {item_id}: {', '.join(kinds)}"
        if "raw" in kinds:
            rd = raw_difference(a.root, b.root, item_id)
            text += (f" (raw: max {rd.max_dn:g} DN, {rd.sites} of {rd.total} sites differ)"
                     if np.isfinite(rd.max_dn) else " (raw: different sizes)")
        report.lines.append(text)
    for label, ids in (("only in A", diff.only_a), ("only in B", diff.only_b)):
        if ids:
            report.lines.append(f"  {label}: {', '.join(ids[:20])}{' ...' if len(ids) > 20 else ''}")
    if diff.index:
        report.lines.append(f"  index files that differ: {', '.join(diff.index)}")
