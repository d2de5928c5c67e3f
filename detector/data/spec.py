"""Dataset specs and weighted mixes of datasets for training.

A spec names one canonical dataset: ``[KIND:]PATH[#SPLIT][@WEIGHT]``, e.g.
``pascalraw:datasets/pascalraw#train@0.7``, ``synth:datasets/bench#train@0.3`` or just
``datasets/demo``. ``KIND`` (``synth`` or ``pascalraw``) is checked against the
manifest's ``source``; without it, the manifest decides. ``WEIGHT`` (default 1) is the
share of the dataset in a mix: a sample is drawn from dataset ``k`` with probability
``weight_k / sum(weights)`` whatever the datasets' sizes (each of its items with weight
``weight_k / (sum(weights) * len_k)``), through a ``WeightedRandomSampler``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from ..errors import InputError

KINDS = ("synth", "pascalraw")
_KIND_RE = re.compile(r"^([A-Za-z][A-Za-z0-9_-]+):")


@dataclass(frozen=True)
class DataSpec:
    """One dataset of a mix. ``kind`` None: taken from the manifest."""

    kind: str | None
    path: Path
    split: str | None = None
    weight: float = 1.0

    def __str__(self) -> str:
        s = f"{self.kind}:" if self.kind else ""
        s += str(self.path)
        if self.split:
            s += f"#{self.split}"
        return s + f"@{self.weight:g}"

    def to_dict(self) -> dict:
        return {"kind": self.kind, "path": str(self.path), "split": self.split,
                "weight": self.weight}


def parse_data_spec(text: str) -> DataSpec:
    """Parse ``[KIND:]PATH[#SPLIT][@WEIGHT]``.

    >>> parse_data_spec("synth:datasets/bench#train@0.3")
    DataSpec(kind='synth', path=PosixPath('datasets/bench'), split='train', weight=0.3)
    >>> parse_data_spec("datasets/demo")
    DataSpec(kind=None, path=PosixPath('datasets/demo'), split=None, weight=1.0)
    """
    if isinstance(text, DataSpec):
        return text
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"dataset spec {text!r} is empty; expected [KIND:]PATH[#SPLIT][@WEIGHT]")
    rest = text.strip()
    kind = None
    m = _KIND_RE.match(rest)
    if m:
        kind = m.group(1).lower()
        if kind not in KINDS:
            raise InputError(f"dataset spec {text!r}: unknown kind {m.group(1)!r}; kinds are "
                             f"{', '.join(KINDS)}")
        rest = rest[m.end():]
    weight = 1.0
    if "@" in rest:
        rest, w = rest.rsplit("@", 1)
        try:
            weight = float(w)
        except ValueError:
            raise InputError(f"dataset spec {text!r}: weight {w!r} is not a number") from None
        if not (math.isfinite(weight) and weight > 0):
            raise InputError(f"dataset spec {text!r}: weight must be a positive number, got {w}")
    split = None
    if "#" in rest:
        rest, split = rest.rsplit("#", 1)
        from rawsight_format.schema import check_id

        check_id(split, f"dataset spec {text!r}: split")
    if not rest:
        raise InputError(f"dataset spec {text!r} has no path")
    return DataSpec(kind=kind, path=Path(rest), split=split, weight=weight)


def build_dataset(specs: Sequence[str | DataSpec], representation: str = "mosaic", *,
                  transforms: Callable | None = None, fill_policy: str = "error",
                  camera_fill: dict | None = None, camera_given: dict | None = None,
                  seed: int = 0
                  ) -> tuple[Any, "Any | None", dict]:
    """Datasets of ``specs`` as one ``ConcatDataset``-like dataset, for one representation.

    Returns ``(dataset, weights, mix)``: ``weights`` a float64 tensor ``[len(dataset)]``
    for ``torch.utils.data.WeightedRandomSampler`` (``None`` for a single spec), ``mix``
    a JSON-able record (specs, sources, counts, probabilities) to save with the run.
    ``camera_fill`` / ``camera_given``: as :class:`~detector.data.dataset.RawDetectionDataset`.
    """
    import torch

    from .dataset import MixedDataset, RawDetectionDataset

    if isinstance(specs, (str, DataSpec)):
        specs = [specs]
    parsed = [parse_data_spec(s) for s in specs]
    if not parsed:
        raise InputError("no dataset given")
    parts = []
    for k, spec in enumerate(parsed):
        ds = RawDetectionDataset(spec.path, representation=representation, split=spec.split,
                                 transforms=transforms, fill_policy=fill_policy,
                                 camera_fill=camera_fill, camera_given=camera_given,
                                 seed=seed + 1000 * k)
        if spec.kind is not None and ds.source != spec.kind:
            raise InputError(f"{spec.path / 'manifest.json'}: source is {ds.source!r}, but the "
                             f"spec {str(spec)!r} says {spec.kind!r}")
        if len(ds) == 0:
            raise InputError(f"{spec}: selects no items")
        parts.append(ds)
    total_w = sum(s.weight for s in parsed)
    mix = {
        "representation": representation,
        "sampling": "weighted" if len(parts) > 1 else "uniform",
        "datasets": [
            dict(spec.to_dict(), source=ds.source, count=len(ds),
                 probability=spec.weight / total_w,
                 manifest_seed=ds.manifest.get("seed"))
            for spec, ds in zip(parsed, parts)],
        "total": sum(len(d) for d in parts),
    }
    dataset = MixedDataset(parts, parsed)
    weights = None
    if len(parts) > 1:
        weights = torch.cat([
            torch.full((len(ds),), spec.weight / (total_w * len(ds)), dtype=torch.float64)
            for spec, ds in zip(parsed, parts)])
    return dataset, weights, mix
