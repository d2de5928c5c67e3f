"""A procedural cloud layer for the sky map (pure numpy; the ``context.clouds`` config
subsection, :attr:`synth.scene.Lighting.clouds`).

Clouds are a seeded fractal value-noise cover on a flat layer above the street: a sky
direction ``d`` (``y`` up) meets the layer at ``(d_x / d_y, d_z / d_y)`` (foreshortened
towards the horizon, where the cover fades to its mean, a haze). The cover is thresholded
so that about ``cover`` of the upper hemisphere's solid angle is cloud.

Physical bounds (:func:`cloudy_relative_sky`): clouds change where the sky's light comes
from, not how much. The cloudy sky is scaled afterwards by :func:`synth.scene.sky.sky_bitmap`
exactly like the clear one, so its horizontal illuminance is the lighting model's
``sky_illuminance_lux`` to the last digit; the sun's direct light is the model's too, and
a disc of :data:`SUN_CLEARING_DEG` around the sun is kept clear, so the sun seen in the
sky is never behind a cloud that its unchanged shadows would contradict.

- ``clear`` skies (sun, twilight): white-grey clouds, brighter towards the sun (forward
  scattering), warm near a low sun (they take part of the sky's colour).
- ``overcast``: the overcast sky's luminance modulated by the cover (darker, greyer
  cloud bases, brighter thin patches), neutral grey.
- ``night``: clouds reflect the urban glow (brighter than the clear night sky, its colour).

Randomness: one ``numpy.random.Generator`` seeded with ``clouds["seed"]`` draws the noise
lattices (same seed, same bytes).

>>> from synth.scene.sky import latlong_directions, direction
>>> dirs = latlong_directions(32, 64)
>>> c = cloud_cover(dirs, direction(40.0, 20.0), {"seed": 3, "cover": 0.5})
>>> c.shape, bool(0.0 <= c.min() and c.max() <= 1.0)
((32, 64), True)
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..units import REC709_LUMA

#: Radius (deg) of the clear disc kept around the sun (faded out to twice the radius).
SUN_CLEARING_DEG = 6.0
#: Noise octaves, lattice size and base frequency (cells per unit of layer distance).
OCTAVES = 5
LATTICE = 64
BASE_FREQUENCY = 0.9
#: Directions this close to the horizon (``d_y``) see the cover at its mean (haze).
HORIZON_FADE = 0.12


def _value_noise(lattice: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Smoothly interpolated periodic value noise of an ``L x L`` lattice at ``(u, v)``
    (lattice units), in [0, 1]."""
    n = lattice.shape[0]
    iu, iv = np.floor(u), np.floor(v)
    fu, fv = u - iu, v - iv
    fu, fv = fu * fu * (3 - 2 * fu), fv * fv * (3 - 2 * fv)
    i0, j0 = iu.astype(np.int64) % n, iv.astype(np.int64) % n
    i1, j1 = (i0 + 1) % n, (j0 + 1) % n
    top = lattice[i0, j0] * (1 - fu) + lattice[i1, j0] * fu
    bottom = lattice[i0, j1] * (1 - fu) + lattice[i1, j1] * fu
    return top * (1 - fv) + bottom * fv


def fractal_noise(rng: np.random.Generator, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Fractal (fBm) value noise at layer coordinates ``(u, v)``: :data:`OCTAVES`
    lattices drawn from ``rng``, each twice the frequency and half the weight of the
    last; in [0, 1]."""
    total = np.zeros(np.shape(u))
    weight_sum = 0.0
    for k in range(OCTAVES):
        lattice = rng.random((LATTICE, LATTICE))
        shift = rng.random(2) * LATTICE
        freq, weight = BASE_FREQUENCY * 2.0 ** k, 0.5 ** k
        total += weight * _value_noise(lattice, u * freq + shift[0], v * freq + shift[1])
        weight_sum += weight
    return total / weight_sum


def _smoothstep(lo: float, hi: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def cloud_cover(dirs: np.ndarray, sun_dir: np.ndarray, clouds: Mapping) -> np.ndarray:
    """Cloud cover in [0, 1] per direction (``dirs`` H x W x 3 of a lat-long map, ``y``
    up); 0 below the horizon and in the sun's clearing (sun above the horizon).
    ``clouds``: ``{"seed": int, "cover": fraction of the sky in [0, 1]}``."""
    rng = np.random.default_rng(int(clouds["seed"]))
    y = dirs[..., 1]
    above = y > 0.0
    dy = np.maximum(y, 0.03)
    noise = fractal_noise(rng, dirs[..., 0] / dy, dirs[..., 2] / dy)
    # Threshold at the (1 - cover) quantile by solid angle (lat-long texels: ~ sin theta).
    solid = np.sqrt(np.maximum(1.0 - y * y, 0.0))
    order = np.argsort(noise[above], kind="stable")
    cum = np.cumsum(solid[above][order])
    k = int(np.searchsorted(cum, (1.0 - float(clouds["cover"])) * cum[-1]))
    threshold = float(noise[above][order][min(k, order.size - 1)])
    cover = _smoothstep(threshold - 0.06, threshold + 0.06, noise)
    haze = np.exp(-y / HORIZON_FADE)
    cover = cover * (1.0 - haze) + float(clouds["cover"]) * haze
    if sun_dir[1] > 0.0:
        gamma_deg = np.degrees(np.arccos(np.clip(dirs @ sun_dir, -1.0, 1.0)))
        cover = cover * _smoothstep(SUN_CLEARING_DEG, 2 * SUN_CLEARING_DEG, gamma_deg)
    return np.where(above, np.clip(cover, 0.0, 1.0), 0.0)


def cloudy_relative_sky(kind: str, rel_rgb: np.ndarray, dirs: np.ndarray,
                        sun_dir: np.ndarray, clouds: Mapping) -> np.ndarray:
    """The sky's relative radiance (H x W x 3, before its absolute scaling) with clouds:
    ``rel_rgb`` (the clear / overcast / night sky) blended with the cloud layer. The
    caller scales the result to the model's horizontal illuminance."""
    cover = cloud_cover(dirs, sun_dir, clouds)[..., None]
    y = np.clip(dirs[..., 1], 0.0, 1.0)[..., None]
    # The reference level: the cos-weighted mean luminance of the sky (its illuminance).
    luma = rel_rgb @ np.asarray(REC709_LUMA)
    weight = y[..., 0] * np.sqrt(np.maximum(1.0 - y[..., 0] ** 2, 0.0))
    mean = float((luma * weight).sum() / max(weight.sum(), 1e-30))
    if kind == "overcast":  # darker cloud bases, brighter thin patches, greyer
        grey = np.broadcast_to(luma[..., None], rel_rgb.shape)
        tone = 1.25 - 0.5 * cover
        return (rel_rgb * (1 - 0.7 * cover) + grey * 0.7 * cover) * tone
    if kind == "night":  # clouds reflect the street lights' glow
        return rel_rgb * (1.0 + 1.2 * cover)
    cos_g = np.clip(dirs @ sun_dir, -1.0, 1.0)[..., None]
    forward = ((1.0 + cos_g) / 2.0) ** 3
    cloud_luma = mean * (0.75 + 0.9 * forward) * (0.85 + 0.15 * y)
    sky_colour = rel_rgb / np.maximum(luma[..., None], 1e-30)
    colour = 0.65 + 0.35 * sky_colour  # white-grey, tinted by the sky (warm near a low sun)
    colour = colour / (colour @ np.asarray(REC709_LUMA))[..., None]
    return rel_rgb * (1.0 - cover) + cloud_luma * colour * cover


def sample_clouds(rng: np.random.Generator, clouds_cfg: Mapping) -> dict | None:
    """``{"seed", "cover"}`` with probability ``clouds_cfg["probability"]``, else None
    (always one uniform draw, then the cover and seed when there are clouds)."""
    if rng.uniform() >= clouds_cfg["probability"]:
        return None
    lo, hi = clouds_cfg["cover"]
    return {"cover": round(float(rng.uniform(lo, hi)), 6),
            "seed": int(rng.integers(0, 2**31 - 1))}


def mean_cover(cover: np.ndarray, dirs: np.ndarray) -> float:
    """Solid-angle-weighted mean of a cover map over the upper hemisphere."""
    y = dirs[..., 1]
    solid = np.where(y > 0.0, np.sqrt(np.maximum(1.0 - y * y, 0.0)), 0.0)
    return float((cover * solid).sum() / solid.sum())
