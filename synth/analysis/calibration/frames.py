"""What calibrate knows about a frame beyond its raw file, and which frames pair.

- :func:`apply_synth_meta`: a synth dataset's DNG (``DATASET/raw/ID.dng``) has a meta file
  (``DATASET/meta/ID.json``) that says how many photosites each stored value averages
  (``sensor.photosites.counts_rgb``), the ADC's white and black level in DN
  (``raw_storage``) and which render the frame comes from (``seed``, ``render_seed``).
- :func:`pair_partners`: the *paired* mode. Frames of one static scene at the same mean
  level (the same render exposed at several ISOs at one brightness, or two frames at one
  setting: the photon-transfer method of EMVA 1288) share the scene's own signal, texture
  and render residual included. For each frame ``a`` the partner ``b`` is the frame of
  its scene whose ISO is closest in ratio (``|1 - ISO_b / ISO_a|`` smallest, the same ISO
  first): a fixed pattern in electrons (DSNU) shows up in DN scaled by the gain, so it
  cancels in ``a - b`` only at equal gain, and leaves ``K_a (K_a - K_b) DSNU^2`` in ``a``'s
  estimate otherwise. Frames whose mean levels differ by more than :data:`MAX_LEVEL_MISMATCH`
  are not paired (a scene that moved, or another exposure).
"""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .rawfile import RawImage

#: Two frames of one scene pair when their mean normalised levels agree within this share.
MAX_LEVEL_MISMATCH = 0.05


def synth_meta_path(raw_path: str) -> Path | None:
    """``DATASET/meta/ID.json`` for ``DATASET/raw/ID.dng``, or ``None``."""
    p = Path(raw_path)
    if p.parent.name != "raw":
        return None
    meta = p.parent.parent / "meta" / f"{p.stem}.json"
    return meta if meta.is_file() else None


def apply_synth_meta(image: RawImage) -> str | None:
    """Fill ``photosites``, ``photosite_span`` and ``scene_key`` of ``image`` from its synth
    meta file where it has one (``"source": "synth"``). Returns a sentence when the meta
    file is unusable."""
    meta_path = synth_meta_path(image.path)
    if meta_path is None:
        return None
    try:
        meta = json.loads(meta_path.read_text())
        if not isinstance(meta, dict) or meta.get("source") != "synth":
            return None  # another canonical dataset's meta (e.g. PASCAL RAW): a camera's raw
        counts = tuple(int(v) for v in meta["sensor"]["photosites"]["counts_rgb"])
        storage = meta.get("raw_storage") or {}
        white_dn = float(storage.get("white_level_dn", image.white_level))
        black_dn = float(storage.get("black_level_dn", image.black_level))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return (f"{meta_path}: unreadable synth meta file ({exc}); {image.path} taken as one "
                f"photosite a value")
    if len(counts) != 3 or min(counts) < 1 or not white_dn > black_dn:
        return (f"{meta_path}: impossible photosite counts or levels; {image.path} taken as one "
                f"photosite a value")
    image.photosites = counts
    image.photosite_span = white_dn - black_dn
    if meta.get("seed") is not None and meta.get("render_seed") is not None:
        image.scene_key = f"{meta['seed']}:{meta['render_seed']}:{image.mosaic.shape}"
    return None


@dataclass(frozen=True)
class Pair:
    """A frame's partner (its noise is what it does not share with it) and the frame whose
    block statistics select the smooth blocks (a third frame of the scene where there is
    one, else the partner: see :func:`synth.analysis.calibration.noise.block_stats`).
    ``partner_gain``: the partner's values are multiplied by it before the difference (the
    ratio of the two frames' brightness, :func:`synth.analysis.calibration.grouping.level_gain`:
    a scene's texture ``t`` seen at gains 1 and ``g`` leaves ``(1 - g) t^2`` in the estimate
    otherwise, e.g. shot-to-shot exposure differences of a camera; 1 for synth's pairs)."""

    partner: RawImage
    selector: RawImage
    partner_gain: float = 1.0


def matched_level(a: RawImage, b: RawImage, box: int = 8) -> bool:
    """Whether two frames of one scene have the same brightness: their means over the
    ``box x box`` areas above 1 % of white (in the two frames' average) agree within
    :data:`MAX_LEVEL_MISMATCH`. Below that the clip at black lifts a noisier frame's mean,
    and averaging over areas keeps a noisier frame's noise from choosing the areas. True
    when fewer than 1 % of the areas are that bright."""
    xa, xb = a.normalised(), b.normalised()
    if xa.shape != xb.shape:
        return False
    h, w = (xa.shape[0] // box) * box, (xa.shape[1] // box) * box
    if h == 0 or w == 0:
        return True

    def areas(x: np.ndarray) -> np.ndarray:
        return x[:h, :w].reshape(h // box, box, w // box, box).mean(axis=(1, 3))

    ma, mb = areas(xa), areas(xb)
    bright = (ma + mb) / 2.0 > 0.01
    if bright.mean() < 0.01:
        return True
    sa, sb = float(ma[bright].mean()), float(mb[bright].mean())
    return abs(sa - sb) <= MAX_LEVEL_MISMATCH * max(sa, sb)


def gain_distance(a: RawImage, b: RawImage) -> float:
    """``|1 - ISO_b / ISO_a|``: how far ``b``'s gain is from ``a``'s (0: the same setting)."""
    return abs(1.0 - b.camera["iso"] / a.camera["iso"])


def choose_pair(a: RawImage, candidates: Sequence[RawImage]) -> Pair:
    """``a``'s selector and partner among frames of its scene at its brightness.

    Selector: the noisiest (highest ISO) candidate: at one brightness it has the most noise,
    so the smoothness tests, whose thresholds scale with the selector's noise, keep the most
    blocks (texture they let through cancels in expectation). Partner: of the others, the
    one closest in gain (:func:`gain_distance`; same ISO first). With one candidate it is both.
    """
    by_noise = sorted(candidates, key=lambda b: (-b.camera["iso"], b.path))
    selector = by_noise[0]
    rest = by_noise[1:] or by_noise
    partner = min(rest, key=lambda b: (gain_distance(a, b), b.camera["iso"], b.path))
    return Pair(partner=partner, selector=selector)


def pair_partners(images: Sequence[RawImage]) -> tuple[dict[str, Pair], list[str]]:
    """Path -> :class:`Pair` (see the module docstring); frames without a partner are absent.

    Returns the pairs and one sentence per frame that has a scene but no partner.
    """
    groups: dict[str, list[RawImage]] = defaultdict(list)
    for image in images:
        if image.scene_key is not None and image.camera.get("iso"):
            groups[image.scene_key].append(image)
    pairs: dict[str, Pair] = {}
    problems: list[str] = []
    for members in groups.values():
        for a in members:
            candidates = [b for b in members if b is not a and b.cfa_pattern == a.cfa_pattern
                          and b.photosites == a.photosites and matched_level(a, b)]
            if not candidates:
                if len(members) > 1:
                    problems.append(f"{a.path}: no frame of its scene at the same brightness to "
                                    f"pair with; its noise comes from the frame alone")
                continue
            pairs[a.path] = choose_pair(a, candidates)
    return pairs, problems
