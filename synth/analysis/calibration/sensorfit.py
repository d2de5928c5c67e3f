"""From raw files to per-ISO noise curves and the sensor model's parameters.

:func:`iso_noise_curves` pools the smooth blocks of every file of one ISO, per channel
(R, G, B; both green planes pool), and fits :func:`synth.analysis.calibration.noise.fit_without_outliers`;
``blocks`` of each ISO records per channel the block size used (``--block`` or half of it,
whichever gives ``S`` the smaller standard error), the blocks seen, kept, and dropped by reason
(``edge``, ``spike``, ``texture``, ``not_flat``, ``constant``, and ``outlier_points``: the
blocks of points left out of the fit), and ``O_pinned``: whether ``O``'s standard error
is within :data:`MAX_O_REL_SE` (frames without dark smooth area give ``S`` only).
:func:`fit_sensor` turns the green curves into the model of :mod:`synth.sensor`, per
photosite (a value that averages ``n`` photosites, ``RawImage.photosites``, has ``n`` times
weaker ``S`` and, up to the storage rounding, ``O``; ``(W - B)`` below is one photosite's):

- conversion gain ``K(ISO) = S n (W - B)`` DN per electron at each ISO; the model's
  ``K = K_base ISO / ISO_base`` is fitted in log space (weights: the blocks each curve rests
  on); its residual is the RMS relative deviation of the per-ISO gains from the line;
- read noise: ``(O - s^2/12) n (W - B)^2 - 1/12 = K^2 pre^2 + post_dn^2`` (DN^2, the
  storage step ``s`` of an averaged value and the photosite's quantisation removed):
  non-negative least squares in ``K^2`` across ISOs gives the part before the gain
  (electrons) and after it (DN, fixed; the profile stores it in electrons at base ISO).
  With one ISO only the total is measurable; the split then keeps the base profile's
  pre-amplifier value.

With ``paired=True`` (:mod:`synth.analysis.calibration.frames`) a frame's noise is what it
does not share with a frame of the same scene (texture, PRNU and render residual cancel;
DSNU only at equal gain). A single frame's variance also holds the fixed patterns (DSNU adds to ``O``, PRNU and
texture to the nuisance ``P x^2``), which the NoiseProfile of a synthetic DNG (temporal
noise only) leaves out.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...errors import InputError
from ...sensor.model import QUANTISATION_VARIANCE_DN2
from .frames import Pair
from .noise import BlockStats, NoiseCurve, binned_points, block_stats, fit_without_outliers
from .rawfile import CHANNELS, RawImage

#: An ISO's curve needs this many smooth blocks and binned points ("enough smooth area").
MIN_SMOOTH_BLOCKS = 100
MIN_POINTS = 6
#: A curve whose RMS relative residual exceeds this is reported as unreliable.
MAX_RESIDUAL = 0.3
#: A curve's ``O`` with a larger relative standard error is not used (half the 30 % target:
#: without smooth area near black, ``O`` is a small share of every point's variance).
MAX_O_REL_SE = 0.15
#: A curve whose ``S`` has a larger relative standard error is reported as unreliable (too
#: few smooth blocks, or their variance scatters far more than noise would).
MAX_S_REL_SE = 0.2


@dataclass
class IsoCurves:
    """The noise curves of one ISO: channel letter -> curve, and what they rest on."""

    iso: float
    files: list[str]
    span: float
    curves: dict[str, NoiseCurve] = field(default_factory=dict)
    unreliable: dict[str, NoiseCurve] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    blocks: dict[str, dict[str, Any]] = field(default_factory=dict)
    photosites: tuple[int, int, int] = (1, 1, 1)
    photosite_span: float | None = None
    paired_files: int = 0

    def photosite_gain_factor(self, channel: str) -> float:
        """``n (W - B)_photosite``: a site's ``S`` times this is one photosite's gain (DN/e-)."""
        return self.photosites[CHANNELS.index(channel)] * (self.photosite_span or self.span)

    def to_dict(self) -> dict[str, Any]:
        out = {"iso": self.iso, "files": len(self.files), "span": self.span,
               "photosites_rgb": list(self.photosites), "paired_files": self.paired_files,
               "curves": {c: v.to_dict() for c, v in self.curves.items()},
               "blocks": {c: dict(v) for c, v in self.blocks.items()},
               "problems": list(self.problems)}
        if self.unreliable:
            out["unreliable"] = {c: v.to_dict() for c, v in self.unreliable.items()}
        return out


def image_block_stats(image: RawImage, block: int = 8, pair: Pair | None = None
                      ) -> dict[int, BlockStats]:
    """Channel index -> pooled block statistics of the image's CFA planes; with a ``pair``
    (partner and selector frames of the same scene), :attr:`BlockStats.paired` too (the
    partner's planes times :attr:`Pair.partner_gain`) and the smoothness tests on the
    selector's planes."""
    theirs = None
    if pair is not None:
        theirs = {c: [pair.partner_gain * p for p in planes]
                  for c, planes in pair.partner.planes().items()}
    chooser = pair.selector.planes() if pair is not None else None
    return {c: BlockStats.concatenate([
        block_stats(p, block, None if theirs is None else theirs[c][i],
                    None if chooser is None else chooser[c][i])
        for i, p in enumerate(planes)]) for c, planes in image.planes().items()}


def no_smooth_blocks_problem(image: RawImage, stats: dict[int, BlockStats]) -> str:
    """One sentence: why an image has no smooth block (mostly black or constant data
    points to a truncated file; otherwise the block tests' reasons)."""
    counts: dict[str, int] = defaultdict(int)
    for channel_stats in stats.values():
        for reason, n in channel_stats.rejection_counts().items():
            counts[reason] += n
    total = sum(counts.values())
    dark = float((image.mosaic <= image.black_level).mean())
    if total == 0 or counts["constant"] > 0.5 * total:
        return (f"{image.path}: no smooth blocks in its image data ({100 * dark:.1f} % of its "
                f"raw values are at or below black; a truncated or blank file?); left out")
    reasons = ", ".join(f"{n} {reason.replace('_', ' ')}" for reason, n in counts.items() if n)
    return (f"{image.path}: no smooth blocks among its {total} ({reasons}: noise too low "
            f"against the scene's texture, e.g. binned or processed data); left out")


def iso_key(iso: float | None) -> float | None:
    """ISO rounded to the nearest 1/3 stop's usual integer, so 399.9 and 400 pool."""
    return None if iso is None else float(round(iso))


def channel_curve(entry: IsoCurves, letter: str, pooled: Mapping[int, BlockStats], *,
                  lo: float, files: int, min_blocks: int, quadratic: bool) -> None:
    """Fit one channel of one ISO into ``entry`` (curve, unreliable or a problem).

    ``pooled``: block size -> the ISO's pooled statistics of the channel, largest first.
    Every size with :data:`MIN_SMOOTH_BLOCKS` smooth blocks and :data:`MIN_POINTS` points
    is fitted and the curve with the smallest standard error of ``S`` kept (smaller blocks
    fit between the edges of small or busy frames; larger ones estimate each block better).
    """
    fits = []
    for block, stats in pooled.items():
        smooth = int(stats.smooth().sum())
        points = binned_points(stats, min_blocks=min_blocks)
        record = {"block": block, "total": len(stats.hh), "smooth": smooth,
                  "dropped": stats.rejection_counts(), "points": len(points)}
        if smooth < MIN_SMOOTH_BLOCKS or len(points) < MIN_POINTS:
            fits.append((math.inf, record, None))
            continue
        curve, outliers = fit_without_outliers(
            points, lo=lo, hi=1.0, step=1.0 / entry.span, files=files, quadratic=quadratic,
            photosites=entry.photosites[CHANNELS.index(letter)],
            photosite_step=1.0 / (entry.photosite_span or entry.span))
        record["dropped"]["outlier_points"] = int(outliers.blocks.sum())
        record["outlier_points"] = {"x": outliers.x.tolist(), "blocks": outliers.blocks.tolist()}
        fits.append((math.inf if curve is None else curve.S_rel_se, record, curve))
    _, record, curve = min(fits, key=lambda f: (f[0], -f[1]["smooth"]))
    entry.blocks[letter] = record
    iso = entry.iso
    if record["smooth"] < MIN_SMOOTH_BLOCKS or record["points"] < MIN_POINTS:
        entry.problems.append(f"ISO {iso:g} {letter}: not enough smooth area ({record['smooth']} "
                              f"smooth blocks of {record['block']} x {record['block']}, "
                              f"{record['points']} points; need {MIN_SMOOTH_BLOCKS} and "
                              f"{MIN_POINTS})")
        return
    if curve is None:
        return
    if curve.residual > MAX_RESIDUAL:
        entry.unreliable[letter] = curve
        entry.problems.append(
            f"ISO {iso:g} {letter}: the fit's residual is {curve.residual:.3g} (over "
            f"{MAX_RESIDUAL}); the smooth blocks are not dominated by sensor noise "
            f"(texture, render noise, processing): left out of the profile")
        return
    if not curve.S_rel_se <= MAX_S_REL_SE:
        entry.unreliable[letter] = curve
        entry.problems.append(
            f"ISO {iso:g} {letter}: S is not pinned by these frames (standard error "
            f"{100 * curve.S_rel_se:.0f} % over {100 * MAX_S_REL_SE:.0f} %, from "
            f"{curve.blocks} smooth blocks): left out of the profile")
        return
    entry.curves[letter] = curve
    entry.blocks[letter]["O_pinned"] = o_pinned(curve)
    if not o_pinned(curve):
        entry.problems.append(
            f"ISO {iso:g} {letter}: O is not pinned by these frames (standard error "
            f"{100 * curve.O_rel_se:.0f} % over {100 * MAX_O_REL_SE:.0f} %; O is at most "
            f"{100 * curve.O_share:.0f} % of any point's variance: too little smooth area near "
            f"black); S is kept, O is left out of the read-noise fit")


def o_pinned(curve: NoiseCurve) -> bool:
    """Whether the curve's ``O`` has a relative standard error within :data:`MAX_O_REL_SE`."""
    return math.isfinite(curve.O_rel_se) and curve.O_rel_se <= MAX_O_REL_SE


def iso_noise_curves(images: Iterable[RawImage], *, block: int = 8, min_blocks: int = 8,
                     quadratic: bool = True, paired: bool = False,
                     partners: Mapping[str, Pair] | None = None
                     ) -> tuple[dict[float, IsoCurves], list[str]]:
    """Per-ISO, per-channel noise curves of ``images``; returns them and the problems found.

    Files without an ISO are left out with a sentence naming them; so is a channel or an
    ISO without enough smooth area (:data:`MIN_SMOOTH_BLOCKS` smooth blocks and
    :data:`MIN_POINTS` points) at ``block`` and at ``block // 2`` (for ``block >= 8``;
    the size whose ``S`` has the smaller standard error is kept).
    A curve whose residual exceeds :data:`MAX_RESIDUAL` or whose ``S`` has a relative
    standard error over :data:`MAX_S_REL_SE` goes to ``unreliable``, reported, and not into
    the sensor fit; one whose ``O`` is not pinned (:func:`o_pinned`) is reported and gives
    ``S`` only. ``paired``: frames of one scene at one level are paired (``partners``, or
    :func:`synth.analysis.calibration.grouping.pair_frames` when not given: synth meta files,
    else the frames' settings and contents) and each paired frame's noise
    is what it does not share with its partner (:attr:`BlockStats.paired`); unpaired frames
    of an ISO pool with paired ones only when none is paired (their texture would bias).
    Values that average several photosites (``RawImage.photosites``) are fitted with the
    model of a mean of photosites each clipped before the average.
    """
    sizes = [block] + ([block // 2] if block >= 8 else [])
    problems: list[str] = []
    images = list(images)
    if paired and partners is None:
        from .grouping import pair_frames

        pairing = pair_frames(images)
        partners = pairing.pairs
        problems += pairing.problems
    partners = dict(partners or {}) if paired else {}
    groups: dict[float, list[tuple[RawImage, dict[int, dict[int, BlockStats]]]]] = defaultdict(list)
    for image in images:
        iso = iso_key(image.camera.get("iso"))
        if iso is None:
            problems.append(f"{image.path}: no ISO in its metadata; left out")
            continue
        stats = {b: image_block_stats(image, b, partners.get(image.path)) for b in sizes}
        if not any(s.smooth().any() for by_size in stats.values() for s in by_size.values()):
            problems.append(no_smooth_blocks_problem(image, stats[block]))
            continue
        groups[iso].append((image, stats))
    out: dict[float, IsoCurves] = {}
    for iso in sorted(groups):
        members = groups[iso]
        if any(m[0].path in partners for m in members):
            members = [m for m in members if m[0].path in partners]
        if len({m[0].photosites for m in members}) > 1:
            problems.append(f"ISO {iso:g}: its files average different numbers of photosites "
                            f"a value; left out")
            continue
        lo = min(-m[0].black_level / m[0].span for m in members)
        entry = IsoCurves(iso=iso, files=[m[0].path for m in members],
                          span=float(np.mean([m[0].span for m in members])),
                          photosites=members[0][0].photosites,
                          photosite_span=members[0][0].photosite_span,
                          paired_files=sum(m[0].path in partners for m in members))
        for c, letter in enumerate(CHANNELS):
            pooled = {b: BlockStats.concatenate([m[1][b][c] for m in members]) for b in sizes}
            # Paired frames share PRNU and texture, which cancel: no P x^2 to absorb.
            channel_curve(entry, letter, pooled, lo=lo, files=len(members),
                          min_blocks=min_blocks, quadratic=quadratic and not entry.paired_files)
        problems += entry.problems
        out[iso] = entry
    return out, problems


@dataclass
class FittedValue:
    """One estimated profile value with the file count and the fit's residual."""

    value: Any
    files: int
    residual: float
    how: str


def fit_gain(curves: Mapping[float, IsoCurves], iso_base: float, channel: str = "G"
             ) -> FittedValue | None:
    """``K_base`` (DN/e- at ``iso_base``) from ``K(ISO) = S (W - B)``, proportional to ISO."""
    rows = [(iso, c.curves[channel].S * c.photosite_gain_factor(channel), c.curves[channel].blocks,
             len(c.files))
            for iso, c in curves.items() if channel in c.curves and c.curves[channel].S > 0]
    if not rows:
        return None
    logs = np.array([math.log(k * iso_base / iso) for iso, k, _, _ in rows])
    weights = np.array([n for _, _, n, _ in rows], dtype=float)
    log_base = float(np.sum(weights * logs) / weights.sum())
    residual = float(np.sqrt(np.sum(weights * (np.exp(logs - log_base) - 1.0) ** 2) / weights.sum()))
    isos = ", ".join(f"{iso:g}: {k:.4g}" for iso, k, _, _ in rows)
    return FittedValue(value=math.exp(log_base), files=sum(r[3] for r in rows), residual=residual,
                       how=f"{channel} shot-noise slope S (W - B) per ISO ({isos} DN/e-), "
                           f"K = K_base ISO / {iso_base:g} fitted in log space")


def fit_read_noise(curves: Mapping[float, IsoCurves], gain_base: float, iso_base: float,
                   base_pre_e: float, channel: str = "G") -> FittedValue | None:
    """Read noise before the gain (e-) and after it (e- at base ISO) from ``O`` across ISOs."""
    from scipy.optimize import nnls

    rows = []
    for iso, c in curves.items():
        if channel not in c.curves or not o_pinned(c.curves[channel]):
            continue
        k = gain_base * iso / iso_base
        n = c.photosites[CHANNELS.index(channel)]
        storage = 1.0 / (12.0 * c.span ** 2) if n > 1 else 0.0  # the mean's storage rounding
        dark_dn2 = (c.curves[channel].O - storage) * n * (c.photosite_span or c.span) ** 2 \
            - QUANTISATION_VARIANCE_DN2
        rows.append((iso, k, max(dark_dn2, 0.0), len(c.files)))
    if not rows:
        return None
    k2 = np.array([r[1] ** 2 for r in rows])
    y = np.array([r[2] for r in rows])
    files = sum(r[3] for r in rows)
    if len({r[0] for r in rows}) >= 2:
        w = 1.0 / np.maximum(y, 1e-12)
        (pre2, post2), _ = nnls(np.stack([k2, np.ones_like(k2)], axis=1) * w[:, None], y * w)
        how = f"NNLS of O (W - B)^2 - 1/12 = K^2 pre^2 + post^2 over {len(rows)} ISOs"
    else:
        pre2 = min(base_pre_e ** 2, float(y[0] / k2[0]))
        post2 = max(float(y[0] - k2[0] * pre2), 0.0)
        how = (f"total from O at ISO {rows[0][0]:g} only; pre-amplifier part kept from the "
               f"base profile ({base_pre_e:g} e-), the rest after the gain")
    pred = k2 * pre2 + post2
    residual = float(np.sqrt(np.mean(((pred - y) / np.maximum(y, 1e-12)) ** 2)))
    value = {"pre_amplifier": float(math.sqrt(pre2)),
             "post_amplifier_at_base_iso": float(math.sqrt(post2) / gain_base)}
    return FittedValue(value=value, files=files, residual=residual, how=how)


def fit_sensor(curves: Mapping[float, IsoCurves], base_profile) -> dict[str, FittedValue]:
    """The noise parameters of the model: ``conversion_gain_dn_per_e_at_base_iso`` and
    ``read_noise_e``, keyed like the profile's fields. Raises when nothing is estimable."""
    gain = fit_gain(curves, base_profile.iso_base)
    if gain is None:
        raise InputError("no ISO had enough smooth area in its green planes to estimate the "
                         "noise (see the problems above)")
    out = {"conversion_gain_dn_per_e_at_base_iso": gain}
    read = fit_read_noise(curves, gain.value, base_profile.iso_base, base_profile.read_noise_pre_e)
    if read is not None:
        out["read_noise_e"] = read
    return out
