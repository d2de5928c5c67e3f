"""Output sites that stand for many photosites: how many, and the statistics of their mean.

The renderer images the whole sensor, so an output mosaic ``W x H`` sites wide on a
profile of ``Wp x Hp`` photosites gives every output site a footprint of
``(Wp / W) x (Hp / H)`` photosites. One output site of colour ``c`` is the **mean of the
photosites of colour c inside its footprint** (R and B: a quarter of the footprint, G:
half), as PASCAL RAW's Bayer-preserving 10x down-sampling makes it (``detector.data.bayer``:
25 R / 50 G / 25 B photosites per site). That is the ``area`` model, the default; the
``single`` model gives each output site one photosite (noise of a full-resolution crop).

A real camera digitises every photosite (round, clip to ``0 .. white``) before anything
averages them, so in deep shadows (a black level of 0 clips negative read noise) and near
white the mean of ``n`` photosites is not the rounded mean of their electrons.
:func:`mean_of_photosites` reproduces the per-photosite chain:

- ``n <= EXACT_PHOTOSITES_MAX`` (or noise before the ADC under ``SMOOTH_NOISE_DN``, or a
  full well that does not read white for sure, ``Digitiser.well_reads_white``: the AR0132's
  sits 0.35 DN above its white): every photosite is simulated (Poisson, full well, read
  noise, gain, round, clip) and averaged;
- otherwise, by moments. Per photosite, the value before the ADC is ``X = K e + noise``
  (``e`` Poisson, exactly as a Poisson-Gaussian mixture below ``POISSON_MIXTURE_MAX_E``
  electrons, each site's terms summed to its own ``mu + 8 (sqrt(mu) + 1)`` electrons, as a
  Gaussian above). With at least 0.5 DN of Gaussian noise before the ADC,
  rounding adds a uniform error uncorrelated with ``X`` (Widrow's quantisation theorem:
  mean unchanged to ~1e-5 DN, variance + 1/12 DN^2); clipping at 0 and white follows from
  the partial moments of ``X`` on ``[0.5, white - 0.5)``. That gives the exact mean
  ``E[q]`` and variance ``V[q]`` of one digitised photosite. The site's value is then the
  linear sum of its ``n`` photosites sampled exactly (``Poisson(n mu)`` electrons plus
  Gaussian read noise of variance ``n sigma^2``), standardised and rescaled to mean ``E[q]``
  and variance ``V[q] / n``: the first two moments are those of the per-photosite chain,
  the shape that of the Poisson sum. Within ``CENSORED_BAND_SD`` standard deviations of 0
  or white the rescaled value is a censored normal instead (:func:`site_values`): the same
  two moments, and an atom at the clip for the sites whose photosites all clipped (a
  Gaussian clipped after averaging would lose both; beyond the well every site reads
  white). Tests: ``tests/test_photosites.py`` against a per-photosite Monte Carlo.

Row noise: the photosites of one output site lie in the ``rows`` photosite rows its
footprint spans, so a site's row noise is the mean of those rows' values (variance
``row^2 / rows`` for G, ``row^2 / (rows / 2)`` for R and B, which use every other row),
not the mean over ``n`` independent photosites. It is applied to the site before the ADC.

Averaged sites are stored without re-quantising: the stored value is ``round(mean_dn * S)``
with ``S = 2^(16 - adc_bits)`` (black and white level scaled by ``S`` too), so a 12-bit
camera's means keep 1/16 DN; the single-photosite model stores DN (``S = 1``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError

#: Fraction of a Bayer footprint's photosites that are R, G, B.
BAYER_FRACTION = (0.25, 0.5, 0.25)
#: Up to this many photosites per site are simulated one by one.
EXACT_PHOTOSITES_MAX = 16
#: Below this Gaussian noise before the ADC (DN), rounding is not smooth: simulate exactly.
SMOOTH_NOISE_DN = 0.5
#: Below this mean (electrons per photosite) the Poisson shot noise is summed exactly.
POISSON_MIXTURE_MAX_E = 12.0
#: Within this many standard deviations of 0 or white, a site's mean of photosites is drawn
#: from a censored normal (the exact two moments, an atom at the clip), not a clipped Gaussian.
CENSORED_BAND_SD = 5.0
#: The moment path needs a full well to read white for sure: its DN this many noise standard
#: deviations above the ADC's clip (else every photosite is simulated).
WELL_MARGIN_SD = 8.0
#: Beyond this many standard deviations below the top clip, the normal CDF is exactly 1.0 and
#: the density exactly 0.0 in float64 (``exp(-800)`` underflows to 0; ``ndtr(8.3)`` is 1.0).
TOP_CLIP_OUT_OF_REACH_SD = 40.0
#: The Poisson mixture sums a site's terms to ``mu + POISSON_TAIL_SD (sqrt(mu) + 1)``
#: electrons (:func:`poisson_terms`) ...
POISSON_TAIL_SD = 8.0
#: ... rounded up to a multiple of this many terms (sites with the same count share one matrix).
POISSON_TERMS_STEP = 4
#: PASCAL RAW's 10x down-sampling: R, G, B photosites per output site (see PAPER.md).
PASCALRAW_PHOTOSITES = (25, 50, 25)
MODELS = ("area", "single")


@dataclass(frozen=True)
class Photosites:
    """How many photosites one output site averages (per channel R, G, B).

    ``rows``: photosite rows that one output row spans (row noise averages over them).
    ``model``: ``area`` (from the profile's resolution), ``single`` or ``given``.
    """

    counts: tuple[int, int, int]
    rows: int
    model: str

    @property
    def single(self) -> bool:
        return self.counts == (1, 1, 1)

    def storage_scale(self, adc_bits: int) -> int:
        """Stored units per DN: 1 for single photosites, else ``2^(16 - adc_bits)``."""
        return 1 if self.single else 2 ** (16 - int(adc_bits))

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "counts_rgb": list(self.counts), "rows": self.rows}


def parse_photosites(value: Any) -> str | tuple[int, int, int]:
    """``area`` / ``single`` / ``N`` / ``R,G,B`` / ``pascalraw`` -> a model name or 3 counts.

    >>> parse_photosites("pascalraw"), parse_photosites("single"), parse_photosites(4)
    ((25, 50, 25), (1, 1, 1), (4, 4, 4))
    """
    flag = "--photosites-averaged"
    if isinstance(value, str):
        text = value.strip().lower()
        if text == "area":
            return "area"
        if text == "single":
            return (1, 1, 1)
        if text == "pascalraw":
            return PASCALRAW_PHOTOSITES
        try:
            value = [int(v) for v in text.split(",")]
        except ValueError:
            raise InputError(f"{flag} must be area, single, N, R,G,B or pascalraw, "
                             f"got {value!r}") from None
    vals = list(value) if isinstance(value, (list, tuple)) else [value]
    if len(vals) == 1:
        vals = vals * 3
    if len(vals) != 3:
        raise InputError(f"{flag} needs one number or three (R,G,B), got {value!r}")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= 100000:
            raise InputError(f"{flag} must be integers in 1..100000, got {value!r}")
    return int(vals[0]), int(vals[1]), int(vals[2])


def area_photosites(sensor_width: int, sensor_height: int, width: int, height: int) -> Photosites:
    """The photosites of each colour inside one output site's footprint (the ``area`` model).

    >>> area_photosites(6016, 4000, 300, 200).counts
    (100, 201, 100)
    """
    footprint = (sensor_width / width) * (sensor_height / height)
    counts = tuple(max(1, int(round(footprint * f))) for f in BAYER_FRACTION)
    rows = max(1, int(round(sensor_height / height)))
    return Photosites(counts=counts, rows=rows, model="area")


def resolve_photosites(spec: str | tuple[int, int, int], sensor_width: int, sensor_height: int,
                       width: int, height: int) -> Photosites:
    """A parsed ``--photosites-averaged`` value for an output of ``width x height`` sites."""
    if spec == "area":
        return area_photosites(sensor_width, sensor_height, width, height)
    counts = tuple(int(v) for v in spec)
    if counts == (1, 1, 1):
        return Photosites(counts=(1, 1, 1), rows=1, model="single")
    # A square footprint holding these counts: G is half of it, one G per photosite row pair.
    rows = max(1, int(round(math.sqrt(2.0 * counts[1]))))
    return Photosites(counts=counts, rows=rows, model="given")


def row_noise_e(rng: np.random.Generator, n_rows: int, photosite_rows: int, sigma_e: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Row noise (electrons) of each output row: (rows of R's parity, rows of B's parity).

    G sites use their mean. With one photosite row per output row both are the same value.
    """
    if photosite_rows <= 1:
        v = rng.standard_normal(n_rows) * sigma_e
        return v, v
    half = max(1.0, photosite_rows / 2.0)
    a = rng.standard_normal(n_rows) * (sigma_e / math.sqrt(half))
    b = rng.standard_normal(n_rows) * (sigma_e / math.sqrt(half))
    return a, b


@dataclass(frozen=True)
class Digitiser:
    """One photosite's chain after its electrons: gain, read noise, black, ADC, white clip."""

    gain_dn_per_e: float
    read_noise_pre_e: float
    read_noise_post_dn: float
    black_dn: float
    adc_max_dn: int
    white_dn: int
    full_well_e: float

    @property
    def high_dn(self) -> int:
        return min(self.adc_max_dn, self.white_dn)

    @property
    def noise_dn(self) -> float:
        """Gaussian noise before the ADC (DN)."""
        return math.hypot(self.gain_dn_per_e * self.read_noise_pre_e, self.read_noise_post_dn)

    @property
    def well_reads_white(self) -> bool:
        """Whether a full well digitises to white for sure (the ADC clips before the well).

        Then the well never shapes a digitised value and the moments ignore it.
        """
        well_dn = self.black_dn + self.gain_dn_per_e * self.full_well_e
        return well_dn >= self.high_dn - 0.5 + WELL_MARGIN_SD * self.noise_dn

    def digitise(self, electrons: np.ndarray, offset_e: np.ndarray, rng: np.random.Generator
                 ) -> np.ndarray:
        """Electrons (after the well) + offsets -> DN of each photosite (float, integer-valued)."""
        x = electrons + offset_e + rng.standard_normal(electrons.shape) * self.read_noise_pre_e
        dn = x * self.gain_dn_per_e
        dn += rng.standard_normal(electrons.shape) * self.read_noise_post_dn
        dn += self.black_dn
        return np.minimum(np.clip(np.floor(dn + 0.5), 0, self.adc_max_dn), self.white_dn)


def _ndtr(x: np.ndarray) -> np.ndarray:
    from scipy.special import ndtr

    return ndtr(x)


def _clipped_moments(m: np.ndarray, s: float, high: float) -> tuple[np.ndarray, np.ndarray]:
    """``E[q]``, ``E[q^2]`` of ``q = clip(round(X), 0, high)``, ``X ~ N(m, s^2)``, ``s >= 0.5``."""
    lo, hi = 0.5, high - 0.5
    a, b = (lo - m) / s, (hi - m) / s
    if np.min(b) > TOP_CLIP_OUT_OF_REACH_SD:
        return _clipped_moments_low(m, s, high, a)
    pa, pb = _ndtr(a), _ndtr(b)
    fa, fb = np.exp(-0.5 * a * a), np.exp(-0.5 * b * b)
    fa, fb = fa / math.sqrt(2 * math.pi), fb / math.sqrt(2 * math.pi)
    z = pb - pa
    e1 = m * z + s * (fa - fb)
    e2 = (m * m + s * s) * z + 2 * m * s * (fa - fb) + s * s * (a * fa - b * fb)
    # Midpoint (Euler-Maclaurin) terms of the integer bins next to the two clip edges.
    e1 = e1 + (fa - fb) / (12.0 * s)
    e2 = e2 + z / 12.0 + (lo * fa - hi * fb) / (6.0 * s)
    top = 1.0 - pb
    return e1 + high * top, e2 + high * high * top


def _clipped_moments_low(m: np.ndarray, s: float, high: float, a: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_clipped_moments` where every ``X`` lies more than
    :data:`TOP_CLIP_OUT_OF_REACH_SD` standard deviations below the top clip (``a``: the
    standard score of the bottom clip). There ``Phi(b)`` is exactly 1.0 and ``phi(b)``
    exactly 0.0 in float64, so the same expressions with those constants folded in give the
    same bits (``x - 0.0 == x``) for half the special-function calls: the dark sites'
    Poisson mixture is most of the sensor model's time."""
    lo = 0.5
    pa = _ndtr(a)
    fa = np.exp(-0.5 * a * a)
    fa = fa / math.sqrt(2 * math.pi)
    z = 1.0 - pa
    e1 = m * z + s * fa
    e2 = (m * m + s * s) * z + 2 * m * s * fa + s * s * (a * fa)
    e1 = e1 + fa / (12.0 * s)
    e2 = e2 + z / 12.0 + (lo * fa) / (6.0 * s)
    top = 0.0  # 1.0 - Phi(b)
    return e1 + high * top, e2 + high * high * top


def poisson_terms(mu_e: np.ndarray) -> np.ndarray:
    """How many Poisson terms ``k = 0, 1, ...`` the mixture of a site of mean ``mu_e``
    electrons sums: at least to ``ceil(mu + 8 sqrt(mu) + 8)``
    (:data:`POISSON_TAIL_SD`), rounded up to a multiple of :data:`POISSON_TERMS_STEP`.

    The Poisson mass left out is below 1.5e-15 for every mean under
    :data:`POISSON_MIXTURE_MAX_E` (largest near 11.7 e-, summed to k = 47).

    >>> poisson_terms(np.array([0.0, 1.0, 11.99])).tolist()
    [12, 20, 52]
    """
    last_k = np.ceil(mu_e + POISSON_TAIL_SD * np.sqrt(mu_e) + POISSON_TAIL_SD)
    step = POISSON_TERMS_STEP
    return (np.ceil((last_k + 1.0) / step) * step).astype(np.int64)


def poisson_mixture_moments(mu_e: np.ndarray, base_dn: np.ndarray, d: Digitiser, *,
                            per_site_range: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``E[q]``, ``E[q^2]`` of one digitised photosite with exactly Poisson electrons.

    ``sum_k P(k; mu) E[q | k electrons]``, ``E[q | k]`` the clipped Gaussian moments of
    ``base_dn + K min(k, well)`` (``d.noise_dn`` of noise). ``mu_e``, ``base_dn``: 1-D, one
    value per site (``base_dn``: black level plus the site's offsets, DN).

    ``per_site_range`` (the default since issue 24): each site sums its own
    :func:`poisson_terms`, the sites grouped by that count (one ``sites x terms`` matrix per
    group), so a site's moments depend only on its own mean and offset; where no term
    reaches the top clip the weighted sums are :func:`_weighted_moments_low`. ``False``:
    every site sums to the largest mean's ``ceil(mu + 8 sqrt(mu) + 8)`` through
    :func:`_clipped_moments` (the path before, to the bit; ``benchmarks/bench_image_path.py``
    compares the two). Both leave out less than 1.5e-15 of every site's Poisson mass.
    """
    from scipy.special import gammaln

    e1 = np.empty(mu_e.shape)
    e2 = np.empty(mu_e.shape)
    if not mu_e.size:
        return e1, e2
    if per_site_range:
        terms = poisson_terms(mu_e)
    else:
        top_e = float(mu_e.max())
        last_k = math.ceil(top_e + POISSON_TAIL_SD * math.sqrt(top_e) + POISSON_TAIL_SD)
        terms = np.full(mu_e.shape, last_k + 1, dtype=np.int64)
    log_mu = np.log(np.maximum(mu_e, 1e-300))
    s_dn, high = d.noise_dn, float(d.high_dn)
    for n_terms in np.unique(terms):
        group = np.flatnonzero(terms == n_terms) if per_site_range else slice(None)
        ks = np.arange(n_terms, dtype=np.float64)
        mu = mu_e[group]
        pk = np.exp(ks[None, :] * log_mu[group][:, None] - mu[:, None]
                    - gammaln(ks + 1.0)[None, :])
        mk = base_dn[group][:, None] + d.gain_dn_per_e * np.minimum(ks[None, :], d.full_well_e)
        if per_site_range and (high - 0.5 - mk.max()) / s_dn > TOP_CLIP_OUT_OF_REACH_SD:
            e1[group], e2[group] = _weighted_moments_low(pk, mk, s_dn)
            continue
        c1, c2 = _clipped_moments(mk, s_dn, high)
        e1[group] = (pk * c1).sum(axis=1)
        e2[group] = (pk * c2).sum(axis=1)
    return e1, e2


def _weighted_moments_low(weights: np.ndarray, m: np.ndarray, s: float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Row sums of ``weights`` x :func:`_clipped_moments_low` (``sites x terms`` arrays; the
    top clip out of reach), with the weights folded in: fewer passes over the matrix.

    With ``a = (lo - m) / s``, ``z = 1 - Phi(a)``, ``f = phi(a)`` the expressions of
    :func:`_clipped_moments_low` are ``E[q] = m z + f (s + 1 / (12 s))`` and
    ``E[q^2] = (m^2 + s^2 + 1/12) z + f (s (m + lo) + lo / (6 s))`` (``s^2 a = s (lo - m)``):
    the same in exact arithmetic, not to the bit (rounding: ~1e-16 of the terms' sizes).
    """
    lo = 0.5
    a = (lo - m) / s
    wz = weights * _ndtr(a)
    np.subtract(weights, wz, out=wz)                  # weights x z
    a *= a
    a *= -0.5
    wf = np.exp(a, out=a)
    wf *= weights                                     # weights x f sqrt(2 pi)
    root = math.sqrt(2 * math.pi)
    sum_wf = wf.sum(axis=1)
    wzm = wz * m
    e1 = wzm.sum(axis=1) + ((s + 1.0 / (12.0 * s)) / root) * sum_wf
    wzm *= m
    wz *= s * s + 1.0 / 12.0
    wzm += wz                                         # weights x z (m^2 + s^2 + 1/12)
    wf *= m
    e2 = wzm.sum(axis=1) + (s / root) * wf.sum(axis=1) \
        + ((s * lo + lo / (6.0 * s)) / root) * sum_wf
    return e1, e2


def photosite_moments(mu_e: np.ndarray, offset_e: np.ndarray, d: Digitiser
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance (DN, DN^2) of one digitised photosite of mean ``mu_e`` electrons.

    Above ``POISSON_MIXTURE_MAX_E`` electrons it needs ``d.well_reads_white``; below, the
    shot noise is an exact Poisson mixture (:func:`poisson_mixture_moments`).
    """
    k = d.gain_dn_per_e
    s_dn = d.noise_dn
    high = float(d.high_dn)
    mu_e = np.asarray(mu_e, dtype=np.float64)
    base = np.broadcast_to(d.black_dn + k * np.asarray(offset_e, dtype=np.float64), mu_e.shape)
    small = mu_e < POISSON_MIXTURE_MAX_E
    e1 = np.empty(mu_e.shape)
    e2 = np.empty(mu_e.shape)
    if not small.all():
        # Gaussian shot noise above POISSON_MIXTURE_MAX_E electrons. Where the well reads
        # white (d.well_reads_white) every photosite that fills it is clipped by the ADC
        # anyway, so the well does not enter: capping the mean at the well would leave a
        # Gaussian's lower half of unclipped photosites on sites far beyond saturation.
        large = ~small
        mu_large = mu_e[large]
        m = base[large] + k * mu_large
        s = np.sqrt(k * k * mu_large + s_dn * s_dn)
        e1[large], e2[large] = _clipped_moments(m, s, high)
    if small.any():
        e1[small], e2[small] = poisson_mixture_moments(mu_e[small], base[small], d)
    return e1, np.maximum(e2 - e1 * e1, 0.0)


def mean_of_photosites(mu_e: np.ndarray, offset_e: np.ndarray, n: int, d: Digitiser,
                       rng: np.random.Generator) -> np.ndarray:
    """The mean DN of ``n`` digitised photosites of mean ``mu_e`` electrons (each site).

    ``offset_e``: the site's offsets before the amplifier (DSNU, row noise), electrons.
    """
    mu_e = np.asarray(mu_e, dtype=np.float64)
    offset_e = np.broadcast_to(np.asarray(offset_e, dtype=np.float64), mu_e.shape)
    if n <= EXACT_PHOTOSITES_MAX or d.noise_dn < SMOOTH_NOISE_DN or not d.well_reads_white:
        total = np.zeros(mu_e.shape)
        for _ in range(n):  # one photosite at a time: memory of one plane
            e = np.minimum(rng.poisson(mu_e).astype(np.float64), d.full_well_e)
            total += d.digitise(e, offset_e, rng)
        return total / n
    mean_q, var_q = photosite_moments(mu_e, offset_e, d)
    # The linear sum of n photosites, sampled exactly, standardised: it gives the shape only
    # (the well and the clips are in mean_q, var_q), so it is not capped at the well.
    mu_sum = mu_e * n
    electrons = rng.poisson(mu_sum).astype(np.float64)
    lin_var_dn = d.gain_dn_per_e ** 2 * mu_sum + n * d.noise_dn ** 2
    lin = (electrons - mu_sum) * d.gain_dn_per_e
    lin += rng.standard_normal(mu_e.shape) * (math.sqrt(n) * d.noise_dn)
    z = lin / np.sqrt(lin_var_dn)
    return site_values(mean_q, var_q / n, z, float(d.high_dn))


def site_values(mean_dn: np.ndarray, var_dn2: np.ndarray, z: np.ndarray, high_dn: float
                ) -> np.ndarray:
    """Values in ``[0, high_dn]`` of mean ``mean_dn`` and variance ``var_dn2``, monotone in ``z``.

    ``z``: standard scores (one per site). Away from the clips, ``mean + z sd``. Within
    ``CENSORED_BAND_SD`` standard deviations of 0 or ``high_dn`` a Gaussian clipped after
    the fact would lose mean and variance (the photosites are clipped before they are
    averaged): there the distance to the clip is a censored normal ``max(0, b (t + z))`` with
    ``t``, ``b`` solved for the exact mean and variance; its atom at the clip stands for
    the sites whose photosites all clipped.

    >>> v = site_values(np.array([4024.999]), np.array([2.6e-4 / 50]), np.array([1.0]), 4025.0)
    >>> float(v[0])
    4025.0
    """
    mean_dn, var_dn2, z = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64)
                                                for a in (mean_dn, var_dn2, z)))
    sd = np.sqrt(var_dn2)
    out = mean_dn + z * sd
    gap_top = high_dn - mean_dn
    near_top = gap_top < CENSORED_BAND_SD * sd
    near_bottom = (mean_dn < CENSORED_BAND_SD * sd) & ~near_top
    if near_top.any():
        out[near_top] = high_dn - censored_normal(gap_top[near_top], var_dn2[near_top],
                                                  -z[near_top])
    if near_bottom.any():
        out[near_bottom] = censored_normal(mean_dn[near_bottom], var_dn2[near_bottom],
                                           z[near_bottom])
    return np.clip(out, 0.0, high_dn)


def _censored_normal_scaled(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``log(Var / E^2)`` and ``E`` of ``max(0, t + Z)``, ``Z ~ N(0, 1)`` (stable to t = -36)."""
    from scipy.special import erfcx

    phi = np.exp(-0.5 * t * t) / math.sqrt(2.0 * math.pi)
    mills = math.sqrt(math.pi / 2.0) * erfcx(-t / math.sqrt(2.0))  # Phi(t) / phi(t)
    first = 1.0 + t * mills                   # E / phi
    second = (t * t + 1.0) * mills + t        # E[.^2] / phi
    return np.log(second / (first * first * phi) - 1.0), first * phi


def censored_normal(mean: np.ndarray, var: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``max(0, b (t + z))`` with ``t``, ``b`` such that its mean and variance are the given ones.

    For ``z ~ N(0, 1)``; any mean > 0 and variance > 0 has one (bisection on ``t``, on which
    ``Var / E^2`` falls monotonically). A mean <= 0 or a variance of 0 gives 0.
    """
    ok = (mean > 0) & (var > 0)
    out = np.zeros(mean.shape)
    if not ok.any():
        return out
    target = np.log(var[ok] / mean[ok] ** 2)
    lo = np.full(target.shape, -36.0)
    hi = np.full(target.shape, CENSORED_BAND_SD + 1.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        above = _censored_normal_scaled(mid)[0] > target
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    t = 0.5 * (lo + hi)
    with np.errstate(over="ignore", invalid="ignore"):
        b = mean[ok] / _censored_normal_scaled(t)[1]
        out[ok] = np.where(t + z[ok] > 0, b * (t + z[ok]), 0.0)
    return out


def row_noise_variance_e2(row_noise_e: float, rows: int) -> tuple[float, float, float]:
    """Variance (electrons^2) of the row noise of an R, G, B output site (see :func:`row_noise_e`).

    The photosites of one site share ``rows`` photosite rows: the variance falls with the rows,
    not with the photosites (R and B use every other row).
    """
    var = float(row_noise_e) ** 2
    if rows <= 1:
        return var, var, var
    half = max(1.0, rows / 2.0)
    return var / half, 0.5 * var / half, var / half
