"""Which frames show the same scene, for ``synth calibrate --paired`` (:func:`pair_frames`).

A synth dataset's frames say it in their meta files (:func:`.frames.pair_partners`). A
camera's own raw files do not: a photographer shoots a static scene two or more times on
a tripod at each ISO, at the same settings. Frames without synth meta form a group when

1. they share the setting (:func:`setting_key`): camera (EXIF Make / Model), mosaic size,
   CFA pattern, photosites a value, ISO and exposure time (within 1 %);
2. they have the same brightness (:func:`.frames.matched_level`: the means of the 8 x 8
   areas above 1 % of white agree within 5 %);
3. their difference is noise alone (:func:`difference_excess`): ``d = x_a - g x_b``
   (normalised values; ``g``, :func:`level_gain`, the ratio of their brightness, takes out
   a camera's shot-to-shot exposure differences; each row's and each column's mean
   removed: banding is temporal noise the HH band does not see),
   ``E = 64 mean(m^2) / mean(d^2) / ((1 - 8 / W) (1 - 8 / H))`` with ``m`` the means of
   ``d`` over 8 x 8 areas (the last factor: what removing the row and column means takes
   from them). Independent pixel noise gives ``E = 1`` whatever its level dependence (an
   area's mean has 1/64 of its pixels' variance); a scene or a camera that moved, another
   framing, flicker that is not uniform over the frame or a moving light leaves structure
   in ``d`` that does not average away, and ``E`` grows with it (128 x 192 frames of
   the test scene, tests/test_calibrate_paired.py: 0.95 for two frames, 6.3 after a
   shift by one pixel, 21 for 3 % flicker in bands, 68 for another scene). Frames agree
   when ``E <= MAX_DIFFERENCE_EXCESS``. The correlation of the two frames' 8 x 8 area means is
   reported too, not tested: it measures the scene's structure against the noise as much
   as the agreement (a plain wall barely correlates with itself in another frame).

Groups are cliques: in path order a frame joins the first group with every member of
which it agrees, else it starts one. In a group of ``n`` frames of one ISO (path order)
frame ``i`` is paired with frame ``i + 1`` and its smooth blocks are chosen on frame
``i + 2`` (mod ``n``; with two frames the partner selects): every frame is once the one
estimated, once the partner and once the selector, so none weighs more than another and
each pair of frames enters once. Groups given by hand (``--pairs FILE``) whose frames
differ in ISO pair as synth's (:func:`.frames.choose_pair`: nearest gain, noisiest
selector). Frames that join no group are named, with the reason, and taken one at a time.
"""

from __future__ import annotations

import math
import os
import shlex
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ...errors import InputError
from .frames import Pair, choose_pair, matched_level, pair_partners
from .rawfile import RawImage

#: Frames agree when their difference's 8 x 8 area means carry at most this multiple of
#: what independent pixel noise gives (1; its sampling error is about ``sqrt(2 / areas)``,
#: 4 % for a 256 x 384 frame).
MAX_DIFFERENCE_EXCESS = 1.5
#: Two exposure times are the same setting when they agree within this share.
EXPOSURE_TOLERANCE = 0.01
#: Side of the areas :func:`difference_excess` and :func:`area_correlation` average over.
AREA_SIDE = 8


def setting_key(image: RawImage) -> tuple:
    """What two frames must share to be frames of one setting (exposure time aside)."""
    iso = image.camera.get("iso")
    return (image.make, image.model, image.mosaic.shape, image.cfa_pattern, image.photosites,
            None if iso is None else round(float(iso)))


def same_exposure(a: RawImage, b: RawImage) -> bool:
    """Exposure times within :data:`EXPOSURE_TOLERANCE` (both unknown counts as the same)."""
    ta, tb = a.camera.get("exposure_time_s"), b.camera.get("exposure_time_s")
    if ta is None or tb is None:
        return ta is None and tb is None
    return abs(ta - tb) <= EXPOSURE_TOLERANCE * max(ta, tb)


def area_means(x: np.ndarray, side: int = AREA_SIDE) -> np.ndarray:
    """``H // side x W // side`` means of ``x`` over ``side x side`` areas."""
    h, w = (x.shape[0] // side) * side, (x.shape[1] // side) * side
    return x[:h, :w].reshape(h // side, side, w // side, side).mean(axis=(1, 3))


def level_gain(a: RawImage, b: RawImage, side: int = AREA_SIDE) -> float:
    """``a``'s brightness over ``b``'s: the ratio of their means over the ``side x side``
    areas above 1 % of white in the two frames' average (1 when under 1 % of them are)."""
    ma, mb = area_means(a.normalised(), side), area_means(b.normalised(), side)
    bright = (ma + mb) / 2.0 > 0.01
    if bright.mean() < 0.01 or float(mb[bright].sum()) <= 0:
        return 1.0
    return float(ma[bright].sum() / mb[bright].sum())


def difference_excess(a: RawImage, b: RawImage, gain: float = 1.0, side: int = AREA_SIDE
                      ) -> float:
    """``E`` of the module docstring for ``x_a - gain x_b`` (1: the frames differ by pixel
    noise only); ``0`` for identical frames (the same file twice), ``inf`` when no whole
    area fits."""
    d = a.normalised() - gain * b.normalised()
    h, w = (d.shape[0] // side) * side, (d.shape[1] // side) * side
    if h <= side or w <= side:
        return math.inf
    d = d[:h, :w]
    d = d - d.mean(axis=1, keepdims=True)
    d = d - d.mean(axis=0, keepdims=True)
    total = float(np.mean(d * d))
    if total == 0.0:
        return 0.0
    removed = (1.0 - side / w) * (1.0 - side / h)
    return side * side * float(np.mean(area_means(d, side) ** 2)) / total / removed


def area_correlation(a: RawImage, b: RawImage) -> float | None:
    """Correlation of the two frames' 8 x 8 area means (``None`` when either is constant)."""
    ma, mb = area_means(a.normalised()).ravel(), area_means(b.normalised()).ravel()
    if ma.size < 2 or ma.std() == 0 or mb.std() == 0:
        return None
    return float(np.corrcoef(ma, mb)[0, 1])


@dataclass(frozen=True)
class Agreement:
    """How well two frames of one setting agree (see the module docstring)."""

    a: str
    b: str
    same_brightness: bool
    gain: float
    difference_excess: float
    correlation: float | None

    @property
    def agrees(self) -> bool:
        return self.same_brightness and 0.0 < self.difference_excess <= MAX_DIFFERENCE_EXCESS

    def why_not(self) -> str:
        """Why the frames do not agree, naming ``b`` (empty when they do)."""
        name = os.path.basename(self.b)
        if not self.same_brightness:
            return (f"its brightness differs from {name}'s by more than 5 % (ratio "
                    f"{self.gain:.3f}: another exposure or light)")
        if self.difference_excess == 0.0:
            return f"it is identical to {name} (the same file twice?)"
        if self.difference_excess > MAX_DIFFERENCE_EXCESS:
            return (f"its difference from {name} is not noise alone (difference excess "
                    f"{self.difference_excess:.3g}, over {MAX_DIFFERENCE_EXCESS}: another scene, "
                    f"a moved camera or subject, or a light that changed)")
        return ""

    def to_dict(self) -> dict[str, Any]:
        return {"a": self.a, "b": self.b, "same_brightness": self.same_brightness,
                "brightness_ratio": self.gain, "difference_excess": self.difference_excess, "correlation": self.correlation,
                "agrees": self.agrees}


def agreement(a: RawImage, b: RawImage) -> Agreement:
    """The tests of the module docstring's points 2 and 3 for ``a`` against ``b``."""
    gain = level_gain(a, b)
    return Agreement(a=a.path, b=b.path, same_brightness=matched_level(a, b), gain=gain,
                     difference_excess=difference_excess(a, b, gain),
                     correlation=area_correlation(a, b))


@dataclass
class Group:
    """Frames of one scene: how they were found, their pairs and the agreements seen."""

    how: str
    members: list[RawImage]
    pairs: dict[str, Pair] = field(default_factory=dict)
    agreements: list[Agreement] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"how": self.how, "files": [m.path for m in self.members],
                "pairs": [{"file": p, "partner": pair.partner.path,
                           "selector": pair.selector.path, "partner_gain": pair.partner_gain}
                          for p, pair in self.pairs.items()],
                "agreement": [g.to_dict() for g in self.agreements]}


@dataclass
class Pairing:
    """Every frame's place: ``pairs`` (path -> :class:`.frames.Pair`), the groups, the frames
    taken alone (path -> reason) and the sentences to report."""

    pairs: dict[str, Pair] = field(default_factory=dict)
    groups: list[Group] = field(default_factory=list)
    alone: dict[str, str] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    def add_group(self, group: Group) -> None:
        self.groups.append(group)
        self.pairs.update(group.pairs)

    def take_alone(self, path: str, reason: str) -> None:
        self.alone[path] = reason
        self.problems.append(f"{path}: not paired ({reason}); its noise comes from the frame alone")

    def to_dict(self) -> dict[str, Any]:
        return {"groups": [g.to_dict() for g in self.groups],
                "alone": [{"file": p, "reason": r} for p, r in self.alone.items()]}


def cyclic_pairs(members: Sequence[RawImage]) -> dict[str, Pair]:
    """Frame ``i`` (path order) -> partner ``i + 1``, selector ``i + 2`` (mod ``n``)."""
    ordered = sorted(members, key=lambda m: m.path)
    n = len(ordered)
    return {m.path: Pair(partner=ordered[(i + 1) % n],
                         selector=ordered[(i + 2) % n] if n > 2 else ordered[(i + 1) % n])
            for i, m in enumerate(ordered)} if n > 1 else {}


def group_pairs(members: Sequence[RawImage]) -> dict[str, Pair]:
    """:func:`cyclic_pairs` for frames of one ISO, :func:`.frames.choose_pair` otherwise;
    each partner scaled to its frame's brightness (:func:`level_gain`)."""
    if len({m.camera.get("iso") for m in members}) == 1:
        pairs = cyclic_pairs(members)
    else:
        pairs = {a.path: choose_pair(a, [b for b in members if b is not a]) for a in members}
    by_path = {m.path: m for m in members}
    return {path: replace(pair, partner_gain=level_gain(by_path[path], pair.partner))
            for path, pair in pairs.items()}


def alone_reason(frame: RawImage, others: Sequence[RawImage]) -> str:
    """Why ``frame`` joined no group among ``others`` of its setting key."""
    same = [o for o in others if same_exposure(frame, o)]
    if not same:
        return "no other frame of its camera, size, ISO and exposure time"
    seen = [agreement(frame, o) for o in same]
    refused = [g for g in seen if not g.agrees]
    if not refused:
        return (f"it agrees with {os.path.basename(seen[0].b)} but not with every frame of "
                f"that one's group")
    return min(refused, key=lambda g: (not g.same_brightness, abs(g.difference_excess - 1))
               ).why_not()


def cliques_of_setting(frames: Sequence[RawImage], pairing: Pairing) -> None:
    """Group frames of one setting key by contents (the module docstring's cliques)."""
    groups: list[Group] = []
    for frame in sorted(frames, key=lambda f: f.path):
        for group in groups:
            if not all(same_exposure(frame, m) for m in group.members):
                continue
            seen = [agreement(frame, m) for m in group.members]
            if all(g.agrees for g in seen):
                group.members.append(frame)
                group.agreements += seen
                break
        else:
            groups.append(Group(how="contents", members=[frame]))
    for group in groups:
        if len(group.members) > 1:
            group.pairs = group_pairs(group.members)
            pairing.add_group(group)
        else:
            frame = group.members[0]
            pairing.take_alone(frame.path, alone_reason(frame, [f for f in frames if f is not frame]))


def pair_by_contents(images: Sequence[RawImage], pairing: Pairing) -> None:
    """Frames without synth meta: by setting key, then by contents."""
    by_setting: dict[tuple, list[RawImage]] = defaultdict(list)
    for image in images:
        if image.camera.get("iso") is None:
            pairing.take_alone(image.path, "no ISO in its metadata")
            continue
        by_setting[setting_key(image)].append(image)
    for key in sorted(by_setting, key=repr):
        cliques_of_setting(by_setting[key], pairing)


def pair_by_synth_meta(images: Sequence[RawImage], pairing: Pairing) -> None:
    """Synth frames: one render at one brightness (:func:`.frames.pair_partners`)."""
    pairs, problems = pair_partners(images)
    pairing.problems += problems
    scenes: dict[str, list[RawImage]] = defaultdict(list)
    for image in images:
        scenes[image.scene_key].append(image)
    for members in scenes.values():
        paired = [m for m in members if m.path in pairs]
        if paired:
            pairing.add_group(Group(how="synth meta", members=paired,
                                    pairs={m.path: pairs[m.path] for m in paired}))
        for m in members:
            if m.path not in pairs:
                pairing.alone[m.path] = ("the only frame of its render" if len(members) == 1
                                         else "no frame of its render at its brightness")
                if len(members) == 1:
                    pairing.problems.append(f"{m.path}: not paired (the only frame of its "
                                            f"render); its noise comes from the frame alone")


def pair_frames(images: Sequence[RawImage], pairs_file: str | os.PathLike | None = None,
                given: Sequence[str | os.PathLike] = ()) -> Pairing:
    """Every frame's partner and selector, or why it has none (the module docstring).

    ``pairs_file``: groups given by hand (:func:`read_pairs_file`; ``given``: every raw
    path of the command line, so a listed file that could not be read is no error).
    """
    pairing = Pairing()
    if pairs_file is not None:
        pair_by_file(images, pairs_file, given, pairing)
        return pairing
    pair_by_synth_meta([im for im in images if im.scene_key is not None], pairing)
    pair_by_contents([im for im in images if im.scene_key is None], pairing)
    return pairing


def read_pairs_file(pairs_file: str | os.PathLike, images: Sequence[RawImage],
                    given: Sequence[str | os.PathLike] = ()) -> list[list[RawImage]]:
    """Groups of ``pairs_file``: one group a line, paths separated by spaces (shell quoting
    for paths with spaces; ``#`` starts a comment; relative paths from the file's folder).
    Every path must be one of the raw files given. Raises :class:`InputError` naming the
    file and line otherwise, or when a file is in two groups."""
    pairs_file = os.fspath(pairs_file)
    try:
        with open(pairs_file, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{pairs_file}: cannot read the pairs file ({exc})") from None
    by_real = {os.path.realpath(im.path): im for im in images}
    known = set(by_real) | {os.path.realpath(p) for p in given}
    folder = os.path.dirname(os.path.abspath(pairs_file))
    groups, seen = [], set()
    for number, line in enumerate(lines, 1):
        try:
            words = shlex.split(line, comments=True)
        except ValueError as exc:
            raise InputError(f"{pairs_file}:{number}: unreadable line ({exc})") from None
        group = []
        for word in words:
            real = os.path.realpath(os.path.join(folder, word))
            if real not in known:
                raise InputError(f"{pairs_file}:{number}: {word} is not among the raw files given")
            if real in seen:
                raise InputError(f"{pairs_file}:{number}: {word} is in two groups")
            seen.add(real)
            if real in by_real:
                group.append(by_real[real])
        if len({(m.mosaic.shape, m.cfa_pattern, m.photosites) for m in group}) > 1:
            raise InputError(f"{pairs_file}:{number}: its frames differ in size, CFA pattern or "
                             f"photosites a value, so they cannot show one scene pixel for pixel")
        if group:
            groups.append(group)
    return groups


def pair_by_file(images: Sequence[RawImage], pairs_file: str | os.PathLike,
                 given: Sequence[str | os.PathLike], pairing: Pairing) -> None:
    """Groups as ``pairs_file`` says; a disagreement is reported, the pairing kept."""
    listed = set()
    for members in read_pairs_file(pairs_file, images, given):
        listed.update(m.path for m in members)
        if len(members) == 1:
            pairing.take_alone(members[0].path, f"alone on its line of {pairs_file}")
            continue
        group = Group(how=f"pairs file {pairs_file}", members=members,
                      pairs=group_pairs(members))
        for path, pair in group.pairs.items():
            seen = agreement(next(m for m in members if m.path == path), pair.partner)
            group.agreements.append(seen)
            if not seen.agrees:
                pairing.problems.append(f"{path}: {seen.why_not()}; paired as {pairs_file} says")
        pairing.add_group(group)
    for image in images:
        if image.path not in listed:
            pairing.take_alone(image.path, f"not in {pairs_file}")
