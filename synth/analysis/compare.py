"""``synth compare A B --out DIR``: how far two sets of raw data are apart, panel by panel.

A and B are canonical datasets (a folder with ``manifest.json``, see
``docs/dataset-format.md``), folders of raw files, or single raw files. Every image is
read once (:func:`item_stats`); the panels, each with one distance in ``compare.json``:

- ``noise``: per ISO present in both (with ``min_images`` images each) and per channel, the
  noise-level curves of :mod:`synth.analysis.calibration.noise`; distance = mean over ISOs,
  channels and levels ``x`` in both curves' ranges of ``|ln(std_A(x) / std_B(x))|``;
- ``levels``: per channel histograms of raw values as a fraction of white
  ``x = (v - black) / (white - black)``; distance = mean over R, G, B of the
  Wasserstein-1 distance (in units of the white level);
- ``clipped_black``, ``clipped_white``: per-image fractions of sites clipped at the bottom
  (raw value 0: the black level itself when it is 0, else the ADC floor below the
  pedestal) / at the white level; Wasserstein-1 between the two sets of fractions;
- ``iso``, ``exposure_time_s``, ``f_number``, ``focal_length_mm``: camera settings;
  Wasserstein-1 of their log2 (stops; focal length: zoom doublings);
- ``classes``: object counts per class; total variation distance of the class frequencies
  (Wasserstein-1 under the 0/1 metric); ``box_size``: Wasserstein-1 of
  ``log2 sqrt(box area / image area)``.

A panel either side cannot fill (raw files carry no labels) has distance ``null`` and a
``note``. Identical inputs give 0 everywhere. The PNG is :mod:`synth.analysis.compare_report`.
"""

from __future__ import annotations

import math
import os
from collections import Counter, defaultdict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from .calibration.noise import BlockStats, NoiseCurve, binned_points, fit_noise_curve
from .calibration.rawfile import CAMERA_KEYS, CHANNELS, RawImage, read_npy_mosaic, read_raw_image
from .calibration.sensorfit import MIN_POINTS, image_block_stats, iso_key

RAW_EXTENSIONS = (".dng", ".nef", ".cr2", ".cr3", ".rw2", ".arw", ".orf", ".raf", ".pef", ".srw")
LEVEL_BINS = 256
COMPARE_FORMAT = "rawsight-compare"


@dataclass
class Item:
    """One image of a source: where its raw data is and what its labels say.

    ``objects``: ``(class name, [x1, y1, x2, y2])`` in pixels; ``camera``: the four settings.
    """

    name: str
    raw_path: Path
    meta: dict[str, Any] = field(default_factory=dict)
    objects: list[tuple[str, list[float]]] = field(default_factory=list)
    labelled: bool = False


def read_dataset(root: str | os.PathLike, report: Callable[[str], None] = lambda s: None
                 ) -> list[Item]:
    """The items of a canonical dataset, read through :mod:`rawsight_format`.

    An unreadable manifest raises; an item whose meta file is bad is reported (one sentence
    naming the file) and skipped.
    """
    from rawsight_format.folder import read_item_meta
    from rawsight_format.manifest import read_manifest

    root = Path(root)
    items = []
    for item_id in read_manifest(root)["ids"]:
        try:
            meta, raw_path, _ = read_item_meta(root, item_id)
            objects = [(str(o.get("class")), [float(v) for v in o.get("box", [])])
                       for o in meta.get("objects") or [] if len(o.get("box", [])) == 4]
        except InputError as exc:
            report(f"skipped: {exc}")
            continue
        except (ValueError, TypeError, AttributeError) as exc:
            report(f"skipped: {root / 'meta' / (item_id + '.json')}: bad objects ({exc})")
            continue
        items.append(Item(name=item_id, raw_path=raw_path, meta=meta, objects=objects,
                          labelled=True))
    return items


def read_source(path: str | os.PathLike, report: Callable[[str], None] = lambda s: None
                ) -> list[Item]:
    """A dataset folder, a folder of raw files (sorted, not recursive) or one raw file."""
    path = Path(path)
    if path.is_dir() and (path / "manifest.json").is_file():
        return read_dataset(path, report)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in RAW_EXTENSIONS and p.is_file())
        if not files:
            raise InputError(f"{path}: neither a dataset (no manifest.json) nor a folder of raw "
                             f"files ({', '.join(RAW_EXTENSIONS)})")
        return [Item(name=p.name, raw_path=p) for p in files]
    if path.is_file():
        return [Item(name=path.name, raw_path=path)]
    raise InputError(f"{path}: no such dataset, folder or raw file")


def load_image(item: Item) -> RawImage:
    """The item's raw data: ``.npy`` with its meta levels, anything else through rawpy."""
    if item.raw_path.suffix.lower() == ".npy":
        return read_npy_mosaic(item.raw_path, item.meta)
    image = read_raw_image(item.raw_path)
    camera = item.meta.get("camera") or {}
    for key in CAMERA_KEYS:  # the dataset's meta is the record of what the camera did
        if isinstance(camera.get(key), (int, float)) and camera[key] > 0:
            image.camera[key] = float(camera[key])
    return image


@dataclass
class ItemStats:
    """What the panels need from one image."""

    name: str
    camera: dict[str, float | None]
    level_hist: np.ndarray          # 3 x LEVEL_BINS counts over x in [0, 1]
    clipped_black: float
    clipped_white: float
    blocks: dict[int, BlockStats]
    lo: float
    span: float
    objects: list[tuple[str, list[float]]]
    labelled: bool
    width: int
    height: int


def item_stats(item: Item, block: int = 8) -> ItemStats:
    image = load_image(item)
    x = image.normalised()
    planes = image.planes()
    edges = np.linspace(0.0, 1.0, LEVEL_BINS + 1)
    hist = np.stack([np.histogram(np.clip(np.concatenate([p.ravel() for p in planes[c]]), 0, 1),
                                  bins=edges)[0] for c in range(3)]).astype(np.float64)
    half_step = 0.5 / image.span
    floor = -image.black_level / image.span  # raw 0: where the ADC clips, below any pedestal
    return ItemStats(name=item.name, camera=dict(image.camera), level_hist=hist,
                     clipped_black=float((x <= floor + half_step).mean()),
                     clipped_white=float((x >= 1.0 - half_step).mean()),
                     blocks=image_block_stats(image, block),
                     lo=-image.black_level / image.span, span=image.span,
                     objects=item.objects, labelled=item.labelled,
                     width=int(x.shape[1]), height=int(x.shape[0]))


def collect(items: Sequence[Item], report: Callable[[str], None], block: int = 8) -> list[ItemStats]:
    """Statistics of every readable item; unreadable ones are reported and skipped."""
    out = []
    for item in items:
        try:
            out.append(item_stats(item, block))
        except InputError as exc:
            report(f"skipped: {exc}")
    return out


# --------------------------------------------------------------------------- panels


def wasserstein(u: Sequence[float], v: Sequence[float], u_weights=None, v_weights=None) -> float | None:
    from scipy.stats import wasserstein_distance

    if len(u) == 0 or len(v) == 0:
        return None
    if u_weights is not None and (np.sum(u_weights) <= 0 or np.sum(v_weights) <= 0):
        return None
    return float(wasserstein_distance(u, v, u_weights, v_weights))


def noise_curves(stats: Sequence[ItemStats], min_images: int) -> dict[str, dict[str, NoiseCurve]]:
    """ISO -> channel -> curve, for ISOs with at least ``min_images`` images."""
    by_iso: dict[float, list[ItemStats]] = defaultdict(list)
    for s in stats:
        iso = iso_key(s.camera.get("iso"))
        if iso is not None:
            by_iso[iso].append(s)
    out: dict[str, dict[str, NoiseCurve]] = {}
    for iso, members in sorted(by_iso.items()):
        if len(members) < min_images:
            continue
        curves = {}
        for c, letter in enumerate(CHANNELS):
            points = binned_points(BlockStats.concatenate([m.blocks[c] for m in members]))
            if len(points) >= MIN_POINTS:
                curve = fit_noise_curve(points, lo=min(m.lo for m in members),
                                        step=1.0 / float(np.mean([m.span for m in members])),
                                        files=len(members))
                if curve is not None:
                    curves[letter] = curve
        if curves:
            out[f"{iso:g}"] = curves
    return out


def noise_distance(a: Mapping[str, Mapping[str, NoiseCurve]], b: Mapping[str, Mapping[str, NoiseCurve]]
                   ) -> tuple[float | None, str]:
    terms = []
    for iso in sorted(set(a) & set(b), key=float):
        for letter in sorted(set(a[iso]) & set(b[iso])):
            ca, cb = a[iso][letter], b[iso][letter]
            lo, hi = max(ca.x_range[0], cb.x_range[0], 1e-4), min(ca.x_range[1], cb.x_range[1])
            if hi <= lo:
                continue
            x = np.geomspace(lo, hi, 32)
            terms.append(float(np.mean(np.abs(np.log(np.maximum(ca.std_at(x), 1e-12)
                                                     / np.maximum(cb.std_at(x), 1e-12))))))
    if not terms:
        return None, "no ISO with a noise curve on both sides"
    return float(np.mean(terms)), f"mean |ln std ratio| over {len(terms)} ISO x channel curves"


def settings_values(stats: Sequence[ItemStats], key: str) -> list[float]:
    return [math.log2(s.camera[key]) for s in stats if s.camera.get(key)]


def box_sizes(stats: Sequence[ItemStats]) -> list[float]:
    out = []
    for s in stats:
        for _, (x1, y1, x2, y2) in s.objects:
            area = max(x2 - x1, 0.0) * max(y2 - y1, 0.0)
            if area > 0:
                out.append(0.5 * math.log2(area / (s.width * s.height)))
    return out


def class_counts(stats: Sequence[ItemStats]) -> Counter:
    return Counter(name for s in stats for name, _ in s.objects)


def total_variation(a: Counter, b: Counter) -> float | None:
    na, nb = sum(a.values()), sum(b.values())
    if na == 0 or nb == 0:
        return None
    return 0.5 * sum(abs(a[k] / na - b[k] / nb) for k in set(a) | set(b))


def panel(distance: float | None, how: str, data: Mapping[str, Any], note: str | None = None
          ) -> dict[str, Any]:
    out = {"distance": distance, "how": how, "data": dict(data)}
    if distance is None:
        out["note"] = note or "not available on both sides"
    return out


def level_panel(a: Sequence[ItemStats], b: Sequence[ItemStats]) -> dict[str, Any]:
    centres = (np.arange(LEVEL_BINS) + 0.5) / LEVEL_BINS
    ha, hb = sum(s.level_hist for s in a), sum(s.level_hist for s in b)
    per = [wasserstein(centres, centres, ha[c], hb[c]) for c in range(3)]
    dist = None if any(d is None for d in per) else float(np.mean(per))
    return panel(dist, "mean over R, G, B of Wasserstein-1 of x = (v - black) / (white - black)",
                 {"per_channel": dict(zip(CHANNELS, per)), "bin_centres": centres.tolist(),
                  "a": (ha / np.maximum(ha.sum(axis=1, keepdims=True), 1)).tolist(),
                  "b": (hb / np.maximum(hb.sum(axis=1, keepdims=True), 1)).tolist()})


def compare_stats(a: Sequence[ItemStats], b: Sequence[ItemStats], *, min_images: int = 1
                  ) -> dict[str, Any]:
    """All panels and their distances (plain data, the content of ``compare.json``)."""
    panels: dict[str, Any] = {}
    curves_a, curves_b = noise_curves(a, min_images), noise_curves(b, min_images)
    dist, how = noise_distance(curves_a, curves_b)
    panels["noise"] = panel(dist, how, {
        side: {iso: {c: {"S": v.S, "O": v.O, "P": v.P, "x_range": v.x_range, "blocks": v.blocks,
                         "files": v.files, "points": v.points} for c, v in curves.items()}
               for iso, curves in cs.items()} for side, cs in (("a", curves_a), ("b", curves_b))},
        note=how)
    panels["levels"] = level_panel(a, b)
    for key in ("clipped_black", "clipped_white"):
        va, vb = [getattr(s, key) for s in a], [getattr(s, key) for s in b]
        panels[key] = panel(wasserstein(va, vb), "Wasserstein-1 of per-image fractions",
                            {"a": va, "b": vb})
    for key in CAMERA_KEYS:
        va, vb = settings_values(a, key), settings_values(b, key)
        panels[key] = panel(wasserstein(va, vb), "Wasserstein-1 of log2 values (stops)",
                            {"a": va, "b": vb})
    labelled = all(s.labelled for s in a) and all(s.labelled for s in b)
    ca, cb = class_counts(a), class_counts(b)
    panels["classes"] = panel(total_variation(ca, cb) if labelled else None,
                              "total variation of class frequencies",
                              {"a": dict(ca), "b": dict(cb)},
                              note="labels on one side only" if not labelled else None)
    ba, bb = box_sizes(a), box_sizes(b)
    panels["box_size"] = panel(wasserstein(ba, bb) if labelled else None,
                               "Wasserstein-1 of log2 sqrt(box area / image area)",
                               {"a": ba, "b": bb},
                               note="labels on one side only" if not labelled else None)
    return panels


def compare(a: str | os.PathLike, b: str | os.PathLike, out: str | os.PathLike, *,
            min_images: int = 1, block: int = 8, plot: bool = True,
            report: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """Compare two sources; write ``compare.json`` (and ``compare.png``) into ``out``."""
    from rawsight_format.jsonio import write_json

    stats = {}
    for side, src in (("a", a), ("b", b)):
        stats[side] = collect(read_source(src, report), report, block)
        if not stats[side]:
            raise InputError(f"{src}: none of its images could be read")
    result = {"format": COMPARE_FORMAT, "a": {"source": str(a), "images": len(stats["a"])},
              "b": {"source": str(b), "images": len(stats["b"])},
              "panels": compare_stats(stats["a"], stats["b"], min_images=min_images)}
    result["distances"] = {k: v["distance"] for k, v in result["panels"].items()}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "compare.json", result)
    if plot:
        from .compare_report import plot_report

        plot_report(result, out / "compare.png")
    return result
