"""The training augmentation a run names: ``--augment`` and its options (issue 21).

``augment`` is ``none``, or a comma-separated set of levers, applied in this order
whatever the order given (:data:`LEVERS`):

- ``paste``: copy-paste of masked objects from another training image, in linear raw
  (:mod:`detector.data.copy_paste`);
- ``reexpose``: the image as a darker or higher-ISO capture, with the noise the sensor
  model says is missing (:mod:`detector.data.reexpose`);
- ``gain``: per-channel gains on the red and blue sites' linear signal, within the spread
  of real cameras' colour responses (:mod:`detector.data.gain`);
- ``jitter``: large-scale jitter, phase kept (:mod:`detector.data.jitter`);
- ``flip``: the phase-preserving horizontal flip (:mod:`detector.data.augment`).

``flip`` alone is exactly today's default (:func:`detector.data.augment.
default_train_transforms`, the same draws and bytes); ``none`` is no augmentation. Every
lever draws from the item's generator seeded with ``(seed, epoch, index)``
(:meth:`detector.data.dataset.RawDetectionDataset.item_rng`), so a run repeats its bytes
and ``--resume`` reaches the same weights.

The options (:class:`AugmentOptions`, ``TrainConfig.augment_options``) carry their units
in their names.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from ..errors import InputError
from .gain import DEFAULT_BLUE_GAIN_RANGE, DEFAULT_RED_GAIN_RANGE

#: The levers in the order they are applied.
LEVERS: tuple[str, ...] = ("paste", "reexpose", "gain", "jitter", "flip")


def parse_augment(text: str) -> str:
    """The canonical form of an ``--augment`` value (levers in :data:`LEVERS` order).

    >>> parse_augment("flip"), parse_augment("none"), parse_augment("flip, jitter")
    ('flip', 'none', 'jitter,flip')
    >>> parse_augment("flip,spin")
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: --augment: unknown lever 'spin'; choose none or a comma-separated set of paste, reexpose, gain, jitter, flip
    """
    names = [t.strip() for t in str(text).split(",") if t.strip()]
    if names == ["none"]:
        return "none"
    choose = f"choose none or a comma-separated set of {', '.join(LEVERS)}"
    for name in names:
        if name not in LEVERS:
            raise InputError(f"--augment: unknown lever {name!r}; {choose}")
    if not names or len(set(names)) != len(names):
        raise InputError(f"--augment {text!r}: {choose}, each at most once")
    return ",".join(n for n in LEVERS if n in names)


def levers(augment: str) -> tuple[str, ...]:
    """The levers of a canonical ``augment`` value (``()`` for ``none``)."""
    spec = parse_augment(augment)
    return () if spec == "none" else tuple(spec.split(","))


@dataclass(frozen=True)
class AugmentOptions:
    """Parameters of the levers (``TrainConfig.augment_options``; unset keys take these)."""

    #: boxes left with less of their area visible (cut by the frame or covered by a pasted
    #: object) become ignore regions (iscrowd); with nothing left they are dropped
    min_visible_fraction: float = 0.3
    #: jitter: the resize factor of the image sides is uniform in [min, max]
    jitter_scale_min: float = 0.3
    jitter_scale_max: float = 2.0
    #: paste: share of the images that receive objects from another image
    paste_probability: float = 0.5
    #: paste: each object of the other image is pasted with this probability (at least one)
    paste_object_probability: float = 0.5
    #: paste: the other image's objects move by up to this fraction of the frame's sides
    paste_max_shift_fraction: float = 0.25
    #: reexpose: share of the images that are re-exposed
    reexpose_probability: float = 0.5
    #: reexpose: the exposure time is shortened by up to this many stops (uniform)
    reexpose_max_darken_stops: float = 2.0
    #: reexpose: the ISO is raised by up to this many stops (uniform)
    reexpose_max_iso_stops: float = 2.0
    #: reexpose: the ISO is never raised above this (None: no limit)
    reexpose_max_iso: float | None = None
    #: gain: share of the images whose red and blue sites get gains
    gain_probability: float = 0.5
    #: gain: the red sites' gain is log-uniform in [min, max] (detector.data.gain: the
    #: spread of real colour responses around the D3200's)
    gain_red_min: float = DEFAULT_RED_GAIN_RANGE[0]
    gain_red_max: float = DEFAULT_RED_GAIN_RANGE[1]
    #: gain: the blue sites' gain is log-uniform in [min, max]
    gain_blue_min: float = DEFAULT_BLUE_GAIN_RANGE[0]
    gain_blue_max: float = DEFAULT_BLUE_GAIN_RANGE[1]

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None) -> "AugmentOptions":
        """Checked options; an unknown key or a value out of range is an InputError."""
        names = {f.name for f in dataclasses.fields(cls)}
        d = dict(d or {})
        unknown = sorted(set(d) - names)
        if unknown:
            raise InputError(f"unknown augmentation option {unknown[0]!r}; options: "
                             f"{', '.join(sorted(names))}")
        for k, v in d.items():
            if v is None and k == "reexpose_max_iso":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"augmentation option {k} is {v!r}; need a finite number")
        opts = cls(**{k: float(v) if v is not None else None for k, v in d.items()})
        opts.check()
        return opts

    def check(self) -> None:
        for name in ("min_visible_fraction", "paste_probability", "paste_object_probability",
                     "paste_max_shift_fraction", "reexpose_probability", "gain_probability"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"augmentation option {name} must be in [0, 1], got {v}")
        if not 0 < self.jitter_scale_min <= self.jitter_scale_max:
            raise InputError(f"jitter scales must be 0 < min <= max, got "
                             f"{self.jitter_scale_min} to {self.jitter_scale_max}")
        for name in ("reexpose_max_darken_stops", "reexpose_max_iso_stops"):
            if getattr(self, name) < 0:
                raise InputError(f"augmentation option {name} must be >= 0 (re-exposure only "
                                 "darkens or adds noise)")
        if self.reexpose_max_iso is not None and self.reexpose_max_iso <= 0:
            raise InputError("augmentation option reexpose_max_iso must be positive")
        for colour in ("red", "blue"):
            lo, hi = getattr(self, f"gain_{colour}_min"), getattr(self, f"gain_{colour}_max")
            if not 0 < lo <= hi:
                raise InputError(f"augmentation options gain_{colour}_min/max must be "
                                 f"0 < min <= max, got {lo} to {hi}")


class SamplePipeline:
    """Sample-level levers (paste, reexpose) then image-level ones (jitter, flip), all from
    the item's one generator (``takes_sample``: the dataset hands it an
    :class:`detector.data.sample.ItemSample` and takes image, target and camera back)."""

    takes_sample = True

    def __init__(self, sample_transforms, image_transforms) -> None:
        self.sample_transforms = list(sample_transforms)
        self.image_transforms = list(image_transforms)
        self.needs_masks = any(getattr(t, "needs_masks", False) for t in self.sample_transforms)

    def __call__(self, sample, *, rng, items):
        for t in self.sample_transforms:
            sample = t(sample, rng=rng, items=items)
        image, target = sample.image, sample.target
        for t in self.image_transforms:
            image, target = t(image, target, rng=rng, representation=sample.representation)
        return sample.replace(image=image, target=target, mask=None, object_ids=None)

    def __repr__(self) -> str:
        return f"SamplePipeline({self.sample_transforms!r}, {self.image_transforms!r})"


def train_transforms(augment: str, options: Mapping[str, Any] | None = None
                     ) -> Callable | None:
    """The training transform of ``augment`` (``None`` for ``none``; see the module doc)."""
    from .augment import Compose, RandomHorizontalFlip, default_train_transforms
    from .jitter import LargeScaleJitter

    names = levers(augment)
    opts = AugmentOptions.from_dict(options)
    if not names:
        return None
    if names == ("flip",):
        return default_train_transforms()
    image_level: list = []
    if "jitter" in names:
        image_level.append(LargeScaleJitter(opts.jitter_scale_min, opts.jitter_scale_max,
                                            opts.min_visible_fraction))
    if "flip" in names:
        image_level.append(RandomHorizontalFlip(0.5))
    sample_level: list = []
    if "paste" in names:
        from .copy_paste import RandomCopyPaste

        sample_level.append(RandomCopyPaste(opts.paste_probability, opts.paste_object_probability,
                                            opts.paste_max_shift_fraction,
                                            opts.min_visible_fraction))
    if "reexpose" in names:
        from .reexpose import RandomReExpose

        sample_level.append(RandomReExpose(opts.reexpose_probability,
                                           opts.reexpose_max_darken_stops,
                                           opts.reexpose_max_iso_stops, opts.reexpose_max_iso))
    if "gain" in names:
        from .gain import RandomChannelGain

        sample_level.append(RandomChannelGain(opts.gain_probability,
                                              (opts.gain_red_min, opts.gain_red_max),
                                              (opts.gain_blue_min, opts.gain_blue_max)))
    if not sample_level:
        return Compose(image_level)
    return SamplePipeline(sample_level, image_level)


def augmentation_notes(dataset, augment: str) -> list[str]:
    """One sentence per lever that is off (or partly off) on ``dataset``, for the run to say
    once: copy-paste without instance masks, re-exposure without noise profiles or on rgb,
    channel gains on rgb."""
    names = levers(augment)
    parts = list(getattr(dataset, "datasets", [dataset]))
    notes = []
    for ds in parts:
        if not hasattr(ds, "has_mask"):
            continue
        n = len(ds)
        if "paste" in names:
            have = sum(ds.has_mask(i) for i in range(n))
            if have < n:
                notes.append(f"copy-paste {'is off' if have == 0 else 'is partly off'} on "
                             f"{ds.root}: {n - have} of {n} items have no instance masks "
                             "(masks/ID.png, format version 2); they neither give nor take "
                             "objects")
        if "gain" in names and ds.representation == "rgb":
            notes.append(f"channel gains are off on {ds.root}: rgb renditions are "
                         "display-referred and get no raw channel gains")
        if "reexpose" in names:
            if ds.representation == "rgb":
                notes.append(f"re-exposure is off on {ds.root}: rgb renditions are "
                             "display-referred and are not re-exposed")
                continue
            have = sum(ds.noise_profile(i) is not None for i in range(n))
            if have < n:
                notes.append(f"re-exposure {'is off' if have == 0 else 'is partly off'} on "
                             f"{ds.root}: {n - have} of {n} items have no noise profile "
                             "(meta dng.noise_profile)")
    return notes


__all__ = ["LEVERS", "AugmentOptions", "SamplePipeline", "parse_augment", "levers",
           "train_transforms", "augmentation_notes"]
