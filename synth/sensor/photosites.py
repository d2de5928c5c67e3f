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

- ``n <= EXACT_PHOTOSITES_MAX`` (or noise before the ADC under ``SMOOTH_NOISE_DN``): every
  photosite is simulated (Poisson, full well, read noise, gain, round, clip) and averaged;
- otherwise, by moments. Per photosite, the value before the ADC is ``X = K e + noise``
  (``e`` Poisson, exactly as a Poisson-Gaussian mixture below ``POISSON_MIXTURE_MAX_E``
  electrons, as a Gaussian above). With at least 0.5 DN of Gaussian noise before the ADC,
  rounding adds a uniform error uncorrelated with ``X`` (Widrow's quantisation theorem:
  mean unchanged to ~1e-5 DN, variance + 1/12 DN^2); clipping at 0 and white follows from
  the partial moments of ``X`` on ``[0.5, white - 0.5)``. That gives the exact mean
  ``E[q]`` and variance ``V[q]`` of one digitised photosite. The site's value is then the
  linear sum of its ``n`` photosites sampled exactly (``Poisson(n mu)`` electrons plus
  Gaussian read noise of variance ``n sigma^2``), standardised and rescaled to mean ``E[q]``
  and variance ``V[q] / n``: the first two moments are those of the per-photosite chain,
  the shape that of the Poisson sum (tests: ``tests/test_photosites.py`` against a
  per-photosite Monte Carlo).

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


def photosite_moments(mu_e: np.ndarray, offset_e: np.ndarray, d: Digitiser
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance (DN, DN^2) of one digitised photosite of mean ``mu_e`` electrons."""
    from scipy.special import gammaln

    k = d.gain_dn_per_e
    s_dn = d.noise_dn
    high = float(d.high_dn)
    mu_e = np.asarray(mu_e, dtype=np.float64)
    base = d.black_dn + k * offset_e
    # Gaussian shot noise above POISSON_MIXTURE_MAX_E electrons; the well caps the mean (the
    # profiles' wells hold more than the white level at every ISO, so the ADC clips first).
    m = base + k * np.minimum(mu_e, d.full_well_e)
    s = np.sqrt(k * k * np.minimum(mu_e, d.full_well_e) + s_dn * s_dn)
    e1, e2 = _clipped_moments(m, s, high)
    small = mu_e < POISSON_MIXTURE_MAX_E
    if small.any():
        mu_small = mu_e[small]
        top_e = float(mu_small.max())
        ks = np.arange(int(math.ceil(top_e + 8.0 * math.sqrt(top_e) + 8.0)) + 1, dtype=np.float64)
        log_mu = np.log(np.maximum(mu_small, 1e-300))[:, None]
        pk = np.exp(ks[None, :] * log_mu - mu_small[:, None] - gammaln(ks + 1.0)[None, :])
        mk = base[small][:, None] + k * np.minimum(ks[None, :], d.full_well_e)
        c1, c2 = _clipped_moments(mk, s_dn, high)
        e1 = e1.copy()
        e2 = e2.copy()
        e1[small] = (pk * c1).sum(axis=1)
        e2[small] = (pk * c2).sum(axis=1)
    return e1, np.maximum(e2 - e1 * e1, 0.0)


def mean_of_photosites(mu_e: np.ndarray, offset_e: np.ndarray, n: int, d: Digitiser,
                       rng: np.random.Generator) -> np.ndarray:
    """The mean DN of ``n`` digitised photosites of mean ``mu_e`` electrons (each site).

    ``offset_e``: the site's offsets before the amplifier (DSNU, row noise), electrons.
    """
    mu_e = np.asarray(mu_e, dtype=np.float64)
    offset_e = np.broadcast_to(np.asarray(offset_e, dtype=np.float64), mu_e.shape)
    if n <= EXACT_PHOTOSITES_MAX or d.noise_dn < SMOOTH_NOISE_DN:
        total = np.zeros(mu_e.shape)
        for _ in range(n):  # one photosite at a time: memory of one plane
            e = np.minimum(rng.poisson(mu_e).astype(np.float64), d.full_well_e)
            total += d.digitise(e, offset_e, rng)
        return total / n
    mean_q, var_q = photosite_moments(mu_e, offset_e, d)
    # The linear sum of n photosites, sampled exactly, standardised.
    mu_sum = mu_e * n
    electrons = np.minimum(rng.poisson(mu_sum).astype(np.float64), d.full_well_e * n)
    lin_var_dn = d.gain_dn_per_e ** 2 * mu_sum + n * d.noise_dn ** 2
    lin = (electrons - mu_sum) * d.gain_dn_per_e
    lin += rng.standard_normal(mu_e.shape) * (math.sqrt(n) * d.noise_dn)
    z = lin / np.sqrt(lin_var_dn)
    out = mean_q + z * np.sqrt(var_q / n)
    return np.clip(out, 0.0, float(d.high_dn))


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
