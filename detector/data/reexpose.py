"""Re-exposure in raw: an image as a valid capture at a darker exposure or a higher ISO
(issue 21, lever 3).

The sensor model (``synth``'s, and the DNG NoiseProfile every synthetic item carries in
``meta["dng"]["noise_profile"]``) gives the variance of a normalised raw value ``x`` as
``S x + O`` per CFA colour, with ``S = K / (n (W - B))`` (``K`` the conversion gain in
DN/e-, proportional to ISO) and ``O`` the read-noise and quantisation floor. A capture of
the same radiance with the exposure time shortened by ``d`` stops (``a = 2^-d``) and the
ISO raised by ``g`` stops (``b = 2^g``) has the signal ``x' = a b x`` and the noise
``S' x' + O'`` with ``S' = b S`` and ``O' = b^2 O`` (read noise constant in electrons).

The scaled image already holds ``(a b)^2 (S x + O) = a b S x' + (a b)^2 O``, so the noise
that is missing, added as a zero-mean Gaussian per photosite, is::

    var_missing(x') = b S (1 - a) x' + O (b^2 - (a b)^2)      # >= 0 for a <= 1, b >= 1

then the values are requantised to the stored step ``1 / (white - black)`` and clipped at
white (and at black when the dataset clips). Only darker or noisier, never cleaner: ``d``
and ``g`` are never negative. The camera vector changes with it (``iso * b``,
``exposure_time_s * a``), so raw-cam sees new (raw, settings) pairs.

What stays approximate: the signal ``x'`` in the variance is estimated from the noisy
value (clamped at 0), as in Brooks et al. 2019 ("Unprocessing images"); ``O' = b^2 O``
keeps the read noise constant in electrons, while a real sensor's input-referred read noise
falls somewhat with ISO (the re-exposed image is then slightly noisier than a real capture,
never cleaner); the shorter exposure keeps the original motion blur and dark current;
sites saturated in the original stay at the scaled white level (their true value was
higher); values the dataset clipped at black lose their negative noise. ``rgb`` renditions
are display-referred and are not re-exposed.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ..errors import InputError
from .bayer import pack_rggb, unpack_rggb
from .sample import ItemSample, plane_noise


def missing_variance(x: torch.Tensor, s: torch.Tensor, o: torch.Tensor, exposure_factor: float,
                     iso_factor: float) -> torch.Tensor:
    """Variance to add to the scaled planes ``x`` (module doc; ``s, o`` broadcast to ``x``).

    >>> float(missing_variance(torch.tensor(0.5), torch.tensor(1e-4), torch.tensor(0.0), 1.0, 2.0))
    0.0
    >>> v = missing_variance(torch.tensor(0.5), torch.tensor(1e-4), torch.tensor(0.0), 0.5, 1.0)
    >>> round(float(v) * 1e5, 4)       # b S (1 - a) x' = 1e-4 x 0.5 x 0.5
    2.5
    """
    a, b = float(exposure_factor), float(iso_factor)
    return b * s * (1.0 - a) * x.clamp_min(0.0) + o * (b * b - (a * b) ** 2)


def reexpose_planes(planes: torch.Tensor, profile, exposure_factor: float, iso_factor: float,
                    level_span: float, rng: np.random.Generator, clip_black: bool = True
                    ) -> torch.Tensor:
    """``4 x h x w`` normalised packed planes (R, G1, G2, B) as the re-exposed capture.

    ``exposure_factor`` ``a`` in (0, 1], ``iso_factor`` ``b`` >= 1; the Gaussian noise comes
    from ``rng`` (one standard normal per site, drawn in C order).
    """
    a, b = float(exposure_factor), float(iso_factor)
    if not (0.0 < a <= 1.0 and b >= 1.0 and math.isfinite(b)):
        raise InputError(f"re-exposure only darkens or raises the ISO: got exposure factor {a}, "
                         f"ISO factor {b}")
    s, o = plane_noise(profile)
    x = planes.to(torch.float32) * (a * b)
    sigma = missing_variance(x, s, o, a, b).sqrt()
    noise = torch.from_numpy(rng.standard_normal(tuple(planes.shape), dtype=np.float32))
    y = x + noise * sigma
    y = torch.round(y * float(level_span)) / float(level_span)
    return y.clamp(0.0, 1.0) if clip_black else y.clamp_max(1.0)


def reexpose(sample: ItemSample, darken_stops: float, iso_stops: float,
             rng: np.random.Generator) -> ItemSample:
    """``sample`` re-exposed by ``darken_stops`` (shorter exposure time) and ``iso_stops``
    (higher ISO); its camera vector changes with it. ``mosaic`` and ``packed`` only."""
    if sample.representation == "rgb":
        raise InputError("rgb renditions are display-referred and cannot be re-exposed")
    if sample.noise_profile is None:
        raise InputError(f"item {sample.index} has no noise profile; it cannot be re-exposed")
    a, b = 2.0 ** -float(darken_stops), 2.0 ** float(iso_stops)
    packed = sample.representation == "packed"
    planes = sample.image if packed else pack_rggb(sample.image[0])
    out = reexpose_planes(planes, sample.noise_profile, a, b, sample.level_span, rng,
                          clip_black=sample.clip)
    image = out if packed else unpack_rggb(out).unsqueeze(0)
    camera = np.array(sample.camera, dtype=np.float64)
    camera[0] *= b
    camera[1] *= a
    return sample.replace(image=image.contiguous(), camera=camera)


class RandomReExpose:
    """With probability ``probability``, re-expose by ``d ~ U[0, max_darken_stops]`` stops of
    exposure time and ``g ~ U[0, max_iso_stops]`` stops of ISO (``g`` capped so the ISO
    stays at most ``max_iso``). Draws, in order: the coin, ``d``, ``g``, then the noise.
    Items without a noise profile, and ``rgb`` images, pass unchanged."""

    takes_sample = True
    needs_masks = False

    def __init__(self, probability: float = 0.5, max_darken_stops: float = 2.0,
                 max_iso_stops: float = 2.0, max_iso: float | None = None) -> None:
        if not 0.0 <= probability <= 1.0 or max_darken_stops < 0 or max_iso_stops < 0:
            raise InputError("re-exposure needs a probability in [0, 1] and stops >= 0")
        self.probability = float(probability)
        self.max_darken_stops, self.max_iso_stops = float(max_darken_stops), float(max_iso_stops)
        self.max_iso = None if max_iso is None else float(max_iso)

    def __call__(self, sample: ItemSample, *, rng: np.random.Generator, items=None
                 ) -> ItemSample:
        coin = rng.random()
        d = float(rng.uniform(0.0, self.max_darken_stops))
        g = float(rng.uniform(0.0, self.max_iso_stops))
        if coin >= self.probability or sample.representation == "rgb" \
                or sample.noise_profile is None:
            return sample
        if self.max_iso is not None:
            g = min(g, max(0.0, math.log2(self.max_iso / float(sample.camera[0]))))
        return reexpose(sample, d, g, rng)

    def __repr__(self) -> str:
        return (f"RandomReExpose(p={self.probability}, darken<={self.max_darken_stops} stops, "
                f"iso<=+{self.max_iso_stops} stops, max_iso={self.max_iso})")


__all__ = ["RandomReExpose", "reexpose", "reexpose_planes", "missing_variance"]
