"""The noise-level function of a CFA plane from the images themselves (no flat fields).

Model (Foi, Trimeche, Katkovnik, Egiazarian, "Practical Poissonian-Gaussian noise modeling
and fitting for single-image raw-data", IEEE TIP 17(10), 2008): a value ``x`` normalised to
the white level has variance ``S x + O`` (shot noise ``S``, signal-independent ``O``), the
DNG NoiseProfile's convention, and is clipped to ``[x_lo, 1]``. Here a third, nuisance term
``P x^2`` absorbs what grows with the square of the signal inside a block (PRNU, fine scene
texture); it is fitted and reported, never written into a profile.

1. :func:`block_stats`: each plane ``h x w`` -> one-level Haar transform (unit-norm
   coefficients, so white noise of variance ``s^2`` gives each detail band ``s^2``). Over
   non-overlapping blocks of ``block x block`` coefficients: the block's level (mean of the
   approximation LL), the HH band's mean square (the noise; HH cancels any locally linear
   signal) and the LH / HL variances about their block means (edges and texture).
2. A block is *smooth* (:meth:`BlockStats.rejections` names the first test a block fails)
   when neither LH nor HL exceeds ``smooth_ratio`` x its HH (``edge``: white noise gives
   ratios near 1; for 64 coefficients ``F(63, 64) > 2`` has probability < 0.3 %), no single
   HH coefficient holds half their energy (``spike``: a hot pixel, a decoding glitch), its
   HH mean square is under :data:`TAIL_RATIO` x the robust (MAD) estimate of the same
   coefficients (``texture``: fine texture and thin lines are heavy-tailed, noise is not),
   and its LL is flat up to a plane within ``smooth_ratio`` x the noise (``not_flat``:
   shading that bends, texture at the scale of the block). Photographs need all four;
   test ramps pass them all.
3. :func:`binned_points`: smooth blocks grouped by level (narrow groups where blocks are
   dense, at most ``1 / bins`` wide unless that leaves fewer than ``min_blocks``): level =
   mean of the blocks' levels, variance = median of their HH mean squares over the median
   that white noise gives among the blocks kept (:func:`smooth_median_factor`: the tests
   look at HH, which shifts it above ``chi^2_k / k``'s median for small blocks).
4. :func:`fit_noise_curve`: robust (soft-L1) weighted least squares of the points against
   the *clipped* model (mean and variance of a Gaussian censored at ``x_lo`` and 1,
   :func:`clipped_moments`), so points near black and white count with their clipping;
   each point's residual is scaled by its standard error, so it weighs as its blocks. The
   Jacobian at the solution gives ``S`` and ``O`` their standard errors
   (:func:`parameter_rel_se`): ``O`` is pinned only by points near black, where it is a
   large share of the variance.
5. :func:`fit_without_outliers`: points far above the first fit (texture that passed the
   tests, pooled into one level) are left out and the curve refitted once.

Two extensions for data that is not one photosite per value or not one frame per scene:

- *binned values* (``photosites > 1``, :func:`mean_of_clipped_photosites`): each value is
  the mean of ``n`` photosites each rounded and clipped by the ADC before the average;
- *paired frames* (:attr:`BlockStats.paired`, :func:`paired_variance`): with a second frame
  of the same scene at the same level, a block's noise is the mean of
  ``HH_a (HH_a - HH_b)``, which the scene's own HH does not bias; its point is the mean over
  the blocks (not the median) with the blocks' scatter as standard error, and the smooth
  blocks are chosen on a third frame (``selector``) so the selection does not look at
  either frame's noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

#: A smooth block's LH and HL variances stay below this multiple of its HH mean square.
SMOOTH_RATIO = 2.0
#: A smooth block's largest squared HH coefficient holds at most this share of their sum
#: (white noise: about 0.15 for 64 coefficients, 0.35 for 16).
SPIKE_SHARE = 0.5
#: A smooth block's HH mean square stays below this multiple of its MAD estimate
#: (white noise, 64 coefficients: the ratio is 1 +- 0.3; texture and edges are heavy-tailed).
TAIL_RATIO = 2.0
#: Relative standard error of a median of chi^2_k / k over ``n`` blocks: ~1.2533 sqrt(2/(k n)).
MEDIAN_EFFICIENCY = 1.2533
#: A point this many standard errors above the first fit is refitted without (texture).
OUTLIER_SE = 4.0
#: Median of |N(0, 1)|: a MAD over this is the standard deviation.
MAD_TO_SIGMA = 0.6745


@dataclass
class BlockStats:
    """Per-block statistics of one or more planes, all 1-D arrays of one length.

    ``level``: mean normalised value; ``hh``: mean square of the HH coefficients (noise
    variance estimate); ``lh``, ``hl``: variances of LH and HL about their block means;
    ``peak``: the largest squared HH coefficient's share of their sum (one hot pixel or
    decoding glitch in a flat block puts the same energy in every band, so the ratio test
    alone would pass it); ``hh_mad``: the HH variance from the median absolute coefficient
    (``(median |HH| / 0.6745)^2``, blind to a few large coefficients: texture and edges
    make ``hh`` exceed it); ``ll_curvature``: 4 x the variance of the block's LL about its
    least-squares plane (a flat or linearly shaded block gives the noise variance, texture
    and shading that bends more). ``coefficients``: HH coefficients per block.
    ``paired``: with a partner frame of the same scene at the same level (:func:`block_stats`'s
    ``partner``), the block mean of ``HH_a (HH_a - HH_b)``: the scene's own HH (texture,
    render residual) is common to both frames and cancels in expectation, the noise of ``a``
    is what is left (``E[(t + e_a)(e_a - e_b)] = var(e_a)``).
    """

    level: np.ndarray
    hh: np.ndarray
    lh: np.ndarray
    hl: np.ndarray
    peak: np.ndarray
    coefficients: int
    hh_mad: np.ndarray | None = None
    ll_curvature: np.ndarray | None = None
    paired: np.ndarray | None = None

    def rejections(self, ratio: float = SMOOTH_RATIO) -> dict[str, np.ndarray]:
        """Why blocks are not smooth: reason -> boolean mask, each block under its first
        failing reason in this order (``constant``, ``edge``, ``spike``, ``texture``,
        ``not_flat``)."""
        hh_mad = self.hh if self.hh_mad is None else self.hh_mad
        curvature = np.zeros_like(self.hh) if self.ll_curvature is None else self.ll_curvature
        tests = {"constant": ~(self.hh > 0),
                 "edge": (self.lh > ratio * self.hh) | (self.hl > ratio * self.hh),
                 "spike": self.peak > SPIKE_SHARE,
                 "texture": self.hh > TAIL_RATIO * hh_mad,
                 "not_flat": curvature > ratio * self.hh}
        out, taken = {}, np.zeros(len(self.hh), dtype=bool)
        for reason, failed in tests.items():
            out[reason] = failed & ~taken
            taken |= failed
        return out

    def smooth(self, ratio: float = SMOOTH_RATIO) -> np.ndarray:
        """Boolean mask of the blocks no test of :meth:`rejections` leaves out."""
        rejected = np.zeros(len(self.hh), dtype=bool)
        for failed in self.rejections(ratio).values():
            rejected |= failed
        return ~rejected

    def rejection_counts(self, ratio: float = SMOOTH_RATIO) -> dict[str, int]:
        """Reason -> number of blocks left out for it (see :meth:`rejections`)."""
        return {k: int(v.sum()) for k, v in self.rejections(ratio).items()}

    @staticmethod
    def concatenate(parts: Sequence[BlockStats]) -> BlockStats:
        if not parts:
            return BlockStats(*(np.zeros(0) for _ in range(5)), coefficients=0,
                              hh_mad=np.zeros(0), ll_curvature=np.zeros(0))
        ks = {p.coefficients for p in parts}
        if len(ks) != 1:
            raise ValueError("block statistics of different block sizes cannot be pooled")
        cat = [np.concatenate([getattr(p, k) for p in parts]) for k in ("level", "hh", "lh", "hl", "peak")]
        optional = {}
        for key in ("hh_mad", "ll_curvature", "paired"):
            if all(getattr(p, key) is not None for p in parts):
                optional[key] = np.concatenate([getattr(p, key) for p in parts])
        return BlockStats(*cat, coefficients=ks.pop(), **optional)


def plane_residual_variance(blocks_2d: np.ndarray) -> np.ndarray:
    """``n x b x b`` blocks -> ``n`` variances about each block's least-squares plane
    (``b^2 - 3`` degrees of freedom)."""
    n, b, _ = blocks_2d.shape
    yy, xx = np.mgrid[0:b, 0:b]
    design = np.stack([np.ones(b * b), yy.ravel() - yy.mean(), xx.ravel() - xx.mean()], axis=1)
    values = blocks_2d.reshape(n, b * b).T
    coef, *_ = np.linalg.lstsq(design, values, rcond=None)
    resid = values - design @ coef
    return (resid * resid).sum(axis=0) / max(b * b - 3, 1)


def haar_bands(plane: np.ndarray, nby: int, nbx: int, side: int
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One-level unit-norm Haar bands LL (the mean), HH, LH, HL of a plane's whole blocks."""
    p = np.asarray(plane, dtype=np.float64)[:nby * side, :nbx * side]
    a, b = p[0::2, 0::2], p[0::2, 1::2]
    c, d = p[1::2, 0::2], p[1::2, 1::2]
    return (a + b + c + d) / 4.0, (a - b - c + d) / 2.0, (a + b - c - d) / 2.0, (a - b + c - d) / 2.0


def block_stats(plane: np.ndarray, block: int = 8, partner: np.ndarray | None = None,
                selector: np.ndarray | None = None) -> BlockStats:
    """Haar statistics of non-overlapping ``block x block`` coefficient blocks of a plane.

    ``plane``: ``h x w`` normalised values; each block covers ``2 block x 2 block`` plane
    pixels. ``partner``: the same plane of another frame of the same scene at the same level
    (same shape); it fills :attr:`BlockStats.paired`. ``selector``: a frame of the same
    scene whose bands give the smoothness tests' statistics (``hh``, ``lh``, ``hl``,
    ``peak``, ``hh_mad``, ``ll_curvature``) instead of ``plane``'s: selecting blocks on a
    frame whose noise is independent of ``plane``'s and ``partner``'s keeps the selection
    from biasing :attr:`BlockStats.paired` (a block kept because its own noise happened to
    pass the tests). ``level`` is always ``plane``'s. Returns empty arrays when the plane
    holds no whole block.
    """
    side = 2 * block
    nby, nbx = plane.shape[0] // side, plane.shape[1] // side
    ll, hh, lh, hl = haar_bands(plane, nby, nbx, side)

    def blocks(band: np.ndarray) -> np.ndarray:
        return band.reshape(nby, block, nbx, block).transpose(0, 2, 1, 3).reshape(nby * nbx, -1)

    level = blocks(ll).mean(axis=1)
    paired = None
    if partner is not None:
        hh_partner = blocks(haar_bands(partner, nby, nbx, side)[1])
        hh_own = blocks(hh)
        paired = (hh_own * (hh_own - hh_partner)).mean(axis=1)
    if selector is not None:
        ll, hh, lh, hl = haar_bands(selector, nby, nbx, side)
    hh_blocks = blocks(hh)
    hh2 = hh_blocks ** 2
    total = hh2.sum(axis=1)
    peak = np.where(total > 0, hh2.max(axis=1) / np.maximum(total, 1e-300), 1.0)
    hh_mad = (np.median(np.abs(hh_blocks), axis=1) / MAD_TO_SIGMA) ** 2
    ll_blocks = blocks(ll).reshape(-1, block, block)
    return BlockStats(level=level, hh=hh2.mean(axis=1),
                      lh=blocks(lh).var(axis=1), hl=blocks(hl).var(axis=1), peak=peak,
                      coefficients=block * block, hh_mad=hh_mad,
                      ll_curvature=4.0 * plane_residual_variance(ll_blocks), paired=paired)


def median_chi2_factor(k: int) -> float:
    """Median of ``chi^2_k / k`` (Wilson-Hilferty): ``(1 - 2 / (9 k))^3``."""
    return (1.0 - 2.0 / (9.0 * k)) ** 3


#: Median HH mean square over the variance among white-noise blocks that *pass* the tests of
#: :meth:`BlockStats.rejections`, by coefficients per block. The tests look at HH (a block
#: whose HH happens to be low fails the edge test, one whose HH is high the texture test), so
#: for small blocks the kept ones are not a plain ``chi^2_k / k`` sample: for 16 coefficients
#: the median is 7.6 % above the chi-square median. Measured on 2^20-pixel white-noise planes
#: (``tests/test_calibrate.py`` checks both against a fresh simulation).
SMOOTH_MEDIAN_FACTOR = {64: 0.9933, 16: 1.0322}


def smooth_median_factor(k: int) -> float:
    """Median of a kept block's HH mean square over the noise variance (see
    :data:`SMOOTH_MEDIAN_FACTOR`; other sizes: :func:`median_chi2_factor`)."""
    return SMOOTH_MEDIAN_FACTOR.get(int(k), median_chi2_factor(k))


@dataclass
class NoisePoints:
    """Binned noise estimates: level ``x``, variance, and the blocks each point rests on."""

    x: np.ndarray
    variance: np.ndarray
    blocks: np.ndarray
    coefficients: int
    #: Relative standard error of each variance where measured (paired frames); else the
    #: median of ``chi^2_k / k``'s (:meth:`relative_se`).
    rel_se: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.x)

    def relative_se(self) -> np.ndarray:
        """Relative standard error of each point's variance."""
        if self.rel_se is not None:
            return self.rel_se
        return MEDIAN_EFFICIENCY * np.sqrt(2.0 / (self.coefficients * self.blocks))

    def subset(self, mask: np.ndarray) -> NoisePoints:
        """The points where ``mask`` is true."""
        return NoisePoints(self.x[mask], self.variance[mask], self.blocks[mask], self.coefficients,
                           None if self.rel_se is None else self.rel_se[mask])


def binned_points(stats: BlockStats, *, bins: int = 40, min_blocks: int = 8,
                  smooth_ratio: float = SMOOTH_RATIO) -> NoisePoints:
    """Smooth blocks binned by level; see the module docstring (step 3).

    Consecutive blocks in level order form one point until it holds ``target`` blocks
    (``max(min_blocks, N / (2 bins))`` of ``N`` smooth blocks) or spans ``1 / bins`` of
    level, whichever comes first, but never fewer than ``min_blocks``: dense levels (the
    shadows of most photos) get many narrow points, sparse ones wide points. A point is
    never narrower than 4 standard errors of a block's level (``sqrt(var / (4 k))`` for
    ``4 k`` pixels a block).
    """
    mask = stats.smooth(smooth_ratio)
    level, hh = stats.level[mask], stats.hh[mask]
    order = np.argsort(level, kind="stable")
    level, hh = level[order], hh[order]
    paired = None if stats.paired is None else stats.paired[mask][order]
    min_blocks = max(int(min_blocks), 1)
    target = max(min_blocks, len(level) // (2 * bins))
    k = max(stats.coefficients, 1)
    factor = smooth_median_factor(k)
    xs, vs, ns, ses = [], [], [], []
    start = 0
    while len(level) - start >= min_blocks:
        by_width = int(np.searchsorted(level, level[start] + 1.0 / bins, side="right"))
        # Never narrower than +-2 standard errors of a block's level: sorting by a level
        # that is itself noisy would otherwise follow the level-variance correlation of
        # clipped data (a flat black floor) instead of the noise-level function.
        level_se = math.sqrt(float(np.median(hh[start:start + min_blocks])) / (4 * k))
        by_noise = int(np.searchsorted(level, level[start] + 4.0 * level_se, side="right"))
        stop = max(start + min_blocks, by_noise, min(start + target, by_width))
        if len(level) - stop < min_blocks:
            stop = len(level)
        xs.append(float(level[start:stop].mean()))
        ns.append(stop - start)
        if paired is None:
            vs.append(float(np.median(hh[start:stop]) / factor))
        else:
            variance, rel_se = paired_variance(paired[start:stop], k)
            vs.append(variance)
            ses.append(rel_se)
        start = stop
    return NoisePoints(np.array(xs), np.array(vs), np.array(ns, dtype=int), stats.coefficients,
                       np.array(ses) if paired is not None else None)


def paired_variance(paired: np.ndarray, coefficients: int) -> tuple[float, float]:
    """The noise variance of a group of paired blocks (:attr:`BlockStats.paired`) and its
    relative standard error.

    The mean, not a median: a block's ``HH_a (HH_a - HH_b)`` is a sum of a chi-square-like
    part and symmetric cross terms (texture times noise), so only the mean is unbiased. Its
    standard error is the blocks' own scatter over ``sqrt(n)``, never below what white noise
    alone gives (``sqrt(2 / (k n))``); a mean at or below 0 (too few blocks) gets an
    infinite one.
    """
    n = len(paired)
    mean = float(paired.mean())
    if mean <= 0:
        return max(mean, 1e-30), math.inf
    scatter = float(paired.std(ddof=1)) / math.sqrt(n) / mean if n > 1 else math.inf
    return mean, max(scatter, math.sqrt(2.0 / (coefficients * n)))


def clipped_moments(mu: np.ndarray, variance: np.ndarray, lo: float, hi: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance of ``N(mu, variance)`` censored to ``[lo, hi]``."""
    from scipy.special import ndtr

    sigma = np.sqrt(np.maximum(variance, 1e-30))
    a, b = (lo - mu) / sigma, (hi - mu) / sigma
    pdf_a, pdf_b = np.exp(-0.5 * a * a) / math.sqrt(2 * math.pi), np.exp(-0.5 * b * b) / math.sqrt(2 * math.pi)
    cdf_a, cdf_b = ndtr(a), ndtr(b)
    inside = cdf_b - cdf_a
    m1 = mu * inside + sigma * (pdf_a - pdf_b)
    m2 = ((mu * mu + sigma * sigma) * inside + 2 * mu * sigma * (pdf_a - pdf_b)
          + sigma * sigma * (np.nan_to_num(a * pdf_a) - np.nan_to_num(b * pdf_b)))
    mean = m1 + lo * cdf_a + hi * (1.0 - cdf_b)
    second = m2 + lo * lo * cdf_a + hi * hi * (1.0 - cdf_b)
    return mean, np.maximum(second - mean * mean, 0.0)


def rounded_floor_moments(mu: np.ndarray, variance: np.ndarray, lo: float, step: float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance of ``N(mu, variance)`` rounded to multiples of ``step`` above
    ``lo`` and clipped there: ``lo + step max(round((y - lo) / step), 0)``.

    ``variance`` includes the rounding's ``step^2 / 12``; the analogue part is the rest.
    Near a black level of 0 with under ~3 steps of noise (a D3200 at ISO 100) the
    continuous censored model is off by a quarter; this is exact there.
    """
    from scipy.special import ndtr

    sigma = np.sqrt(np.maximum(variance - step * step / 12.0, (0.05 * step) ** 2))
    top = int(np.ceil(float(np.max((mu - lo) / step + 10.0 * sigma / step)))) + 2
    k = np.arange(max(top, 2), dtype=np.float64)
    upper = ndtr((lo + (k[None, :] + 0.5) * step - mu[:, None]) / sigma[:, None])
    prob = np.diff(np.concatenate([np.zeros((len(mu), 1)), upper], axis=1), axis=1)
    values = lo + k * step
    mean = prob @ values
    second = prob @ (values * values)
    return mean, np.maximum(second - mean * mean, 0.0)


def clipped_variance_at(x: np.ndarray, params: Sequence[float], lo: float, hi: float = 1.0,
                        step: float | None = None, photosites: int = 1,
                        photosite_step: float | None = None) -> np.ndarray:
    """Variance of a clipped observation whose *observed* mean is ``x``, model ``S, O, P``.

    ``step``: the quantisation step (normalised units); where given, levels within a few
    noise deviations of ``lo`` with under 3 steps of noise use
    :func:`rounded_floor_moments`, elsewhere the continuous :func:`clipped_moments`.
    ``photosites``: each value is the mean of this many photosites, each digitised (rounded
    to ``photosite_step``, default ``step``, and clipped at ``lo`` and ``hi``) before the
    average (:func:`mean_of_clipped_photosites`).
    """
    if photosites > 1:
        return mean_of_clipped_photosites(x, params, lo, hi, step, photosites, photosite_step)
    s, o, p = params
    sigma_lo = math.sqrt(max(s * max(lo, 0.0) + o + p * lo * lo, 1e-30))
    sigma_hi = math.sqrt(max(s * hi + o + p * hi * hi, 1e-30))
    mu = np.unique(np.concatenate([np.linspace(lo - 0.05, hi + 0.2, 1500),
                                   lo + sigma_lo * np.linspace(-8.0, 12.0, 400),
                                   hi + sigma_hi * np.linspace(-12.0, 8.0, 400)]))
    signal = np.maximum(mu, 0.0)  # below black there is no shot noise, only O
    variance = np.maximum(s * signal + o + p * signal * signal, 0.0)
    mean, var = clipped_moments(mu, variance, lo, hi)
    if step is not None and step > 0:
        near = (mu - lo < 6.0 * np.sqrt(variance)) & (variance < 9.0 * step * step) & (mu > lo - 0.01)
        if near.any():
            mean[near], var[near] = rounded_floor_moments(mu[near], variance[near], lo, step)
    mean = np.maximum.accumulate(mean)  # monotone for interpolation
    return np.interp(x, mean, var)


def mean_of_clipped_photosites(x: np.ndarray, params: Sequence[float], lo: float, hi: float,
                               step: float | None, photosites: int,
                               photosite_step: float | None) -> np.ndarray:
    """Variance at observed mean ``x`` of the mean of ``n = photosites`` photosites, each
    clipped and rounded by the ADC before the average (a binned or down-sampled raw).

    ``S, O`` are the site's (the NoiseProfile's): one photosite has ``n S`` and
    ``n (O - step^2 / 12)`` (the storage rounding of the mean, ``step``, happens once, after
    the average). The photosite's censored, rounded moments (:func:`clipped_variance_at`
    with one photosite) give the site's mean, its variance over ``n`` plus the storage
    rounding; ``P x^2`` (texture, PRNU of the site) is added at the site. Near black a site
    of many photosites is *not* a censored normal: its mean stays above black and its
    variance is ``var(max(0, N(mu, n S mu + n O))) / n``, which the site-level model
    misses by orders of magnitude.
    """
    s, o, p = params
    n = float(photosites)
    storage = step * step / 12.0 if step else 0.0
    one = clipped_variance_at(x, [n * s, n * max(o - storage, 1e-30), 0.0], lo, hi,
                              photosite_step if photosite_step else step)
    x = np.asarray(x, dtype=np.float64)
    return one / n + storage + p * x * x


@dataclass
class NoiseCurve:
    """A fitted noise-level function ``var = S x + O (+ P x^2)`` of one channel.

    ``residual``: RMS relative deviation of the points from the fitted clipped model, each
    point weighted by its blocks;
    ``blocks``: smooth blocks used; ``files``: files pooled; points for plots and reports.
    ``S_rel_se``, ``O_rel_se``: relative standard errors of ``S`` and ``O`` from the fit's
    Jacobian (Gauss-Newton covariance, scaled up by the reduced chi-square when the points
    scatter more than their block counts explain); ``O_share``: the largest share ``O``
    has in the model variance at any point (``O / (S x + O + P x^2)`` at the darkest one).
    Without smooth area near black, ``O`` adds little to any point and stays unpinned.
    """

    S: float
    O: float
    P: float
    residual: float
    blocks: int
    files: int
    x_range: list[float]
    points: dict = field(default_factory=dict)
    S_rel_se: float = math.inf
    O_rel_se: float = math.inf
    O_share: float = 0.0

    def to_dict(self) -> dict:
        """Plain values; a standard error that no fit bounds (``inf``) becomes ``None``."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in asdict(self).items()}

    def std_at(self, x: np.ndarray) -> np.ndarray:
        """Unclipped noise standard deviation at normalised level ``x``."""
        x = np.asarray(x, dtype=np.float64)
        return np.sqrt(np.maximum(self.S * x + self.O + self.P * x * x, 0.0))


def initial_guess(points: NoisePoints, lo: float) -> np.ndarray:
    """Non-negative linear least squares of the unclipped points: S, O, P."""
    from scipy.optimize import nnls

    keep = points.x < 0.9
    if keep.sum() < 3:
        keep = np.ones(len(points), dtype=bool)
    x, v, n = points.x[keep], points.variance[keep], points.blocks[keep]
    w = np.sqrt(n) / np.maximum(v, 1e-30)
    a = np.stack([np.maximum(x, 0.0), np.ones_like(x), np.maximum(x, 0.0) ** 2], axis=1) * w[:, None]
    guess, _ = nnls(a, v * w)
    floor = max(float(np.median(points.variance)) * 1e-3, 1e-14)
    return np.maximum(guess, [floor, floor, 0.0])


def fit_noise_curve(points: NoisePoints, *, lo: float = 0.0, hi: float = 1.0,
                    step: float | None = None, files: int = 1, quadratic: bool = True,
                    photosites: int = 1, photosite_step: float | None = None) -> NoiseCurve | None:
    """Robust fit of the clipped model to the points; ``None`` with fewer than 3 points.

    Residuals are ``ln(observed / model) / standard error`` (symmetric, so scattered points
    cannot push the model above them all) with the relative standard error of a median of
    ``chi^2_k / k`` over ``n`` blocks; soft-L1 loss (scale 2) tempers outliers
    (blocks with texture the smoothness test let through). ``quadratic=False`` fixes
    ``P = 0`` (the plain Poissonian-Gaussian model). ``lo``, ``hi``: the clip levels
    (normalised: raw 0 is ``-black / (white - black)``, white is 1); ``step``: one stored
    unit, ``1 / (white - black)``.
    """
    from scipy.optimize import least_squares

    if len(points) < 3:
        return None
    guess = initial_guess(points, lo)
    v_min, v_max = float(points.variance.min()), float(points.variance.max())
    scale = np.array([max(guess[0], 1e-6 * v_max), max(guess[1], v_min, 1e-30),
                      max(guess[2], guess[0], 1e-12)])
    se_rel = points.relative_se()
    n_params = 3 if quadratic else 2

    def params_of(u: np.ndarray) -> list[float]:
        return list(u * scale[:n_params]) + [0.0] * (3 - n_params)

    def residuals(u: np.ndarray) -> np.ndarray:
        model = clipped_variance_at(points.x, params_of(u), lo, hi, step, photosites, photosite_step)
        return np.log(np.maximum(points.variance, 1e-30) / np.maximum(model, 1e-30)) / se_rel

    # Two starts: the linear guess, and the same with O at the quietest point's variance
    # (the linear guess can put O near 0 when the darkest points are clipped).
    starts = [guess[:n_params] / scale[:n_params], np.array([guess[0], v_min, guess[2]])[:n_params]
              / scale[:n_params]]
    result = min((least_squares(residuals, np.maximum(u0, 0.0), bounds=(0.0, np.inf),
                                loss="soft_l1", f_scale=2.0) for u0 in starts),
                 key=lambda r: r.cost)
    s, o, p = params_of(result.x)
    model = clipped_variance_at(points.x, [s, o, p], lo, hi, step, photosites, photosite_step)
    rel = (points.variance - model) / np.maximum(model, 1e-30)
    weights = points.blocks / points.blocks.sum()
    rel_se = parameter_rel_se(result, scale[:n_params])
    signal = np.maximum(points.x, 0.0)
    o_share = o / np.maximum(s * signal + o + p * signal * signal, 1e-30)
    return NoiseCurve(S=float(s), O=float(o), P=float(p),
                      residual=float(np.sqrt(np.sum(weights * rel * rel))),
                      blocks=int(points.blocks.sum()), files=int(files),
                      x_range=[float(points.x.min()), float(points.x.max())],
                      points={"x": points.x.tolist(), "variance": points.variance.tolist(),
                              "blocks": points.blocks.tolist()},
                      S_rel_se=float(rel_se[0]), O_rel_se=float(rel_se[1]),
                      O_share=float(o_share.max()))


def parameter_rel_se(result, scale: np.ndarray) -> np.ndarray:
    """Relative standard errors of the fitted parameters of a :func:`scipy.optimize.least_squares`
    result whose residuals are already in standard errors: ``sqrt(diag((J^T J)^+) chi2_red)``
    over the value, ``chi2_red = max(1, 2 cost / (m - n))`` (``inf`` for a value of 0)."""
    jac = np.asarray(result.jac, dtype=np.float64)
    m, n = jac.shape
    chi2_red = max(1.0, 2.0 * float(result.cost) / max(m - n, 1))
    cov = np.linalg.pinv(jac.T @ jac) * chi2_red
    se = np.sqrt(np.maximum(np.diag(cov), 0.0)) * scale
    value = np.asarray(result.x, dtype=np.float64) * scale
    return np.where(value > 0, se / np.maximum(value, 1e-300), np.inf)


def fit_without_outliers(points: NoisePoints, *, outlier_se: float = OUTLIER_SE, **kwargs
                         ) -> tuple[NoiseCurve | None, NoisePoints]:
    """:func:`fit_noise_curve`, then once more without the points more than ``outlier_se``
    standard errors (and 25 %) above the fitted curve: texture the block tests let through
    only ever adds variance. Returns the curve and the points it left out."""
    curve = fit_noise_curve(points, **kwargs)
    if curve is None:
        return None, points.subset(np.zeros(len(points), dtype=bool))
    model = clipped_variance_at(points.x, [curve.S, curve.O, curve.P], kwargs.get("lo", 0.0),
                                kwargs.get("hi", 1.0), kwargs.get("step"),
                                kwargs.get("photosites", 1), kwargs.get("photosite_step"))
    se_rel = points.relative_se()
    z = np.log(np.maximum(points.variance, 1e-30) / np.maximum(model, 1e-30)) / se_rel
    outlier = (z > outlier_se) & (points.variance > 1.25 * model)
    if not outlier.any() or len(points) - int(outlier.sum()) < 3:
        return curve, points.subset(np.zeros(len(points), dtype=bool))
    refit = fit_noise_curve(points.subset(~outlier), **kwargs)
    return refit, points.subset(outlier)
