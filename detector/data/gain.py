"""Channel-gain jitter in raw: the image as another camera's colour response would record it
(issue 21, lever 6: "another camera").

Cameras differ in how strongly their red and blue photosites respond relative to green:
a neutral (D65 white) surface gives each camera its own R/G and B/G raw ratios (the
inverse of its white-balance multipliers; DNG ``AsShotNeutral``). A model trained on one
sensor sees one pair of ratios only. This lever multiplies the linear signal above black
of the red sites by ``g_R`` and of the blue sites by ``g_B`` (the two green sites keep
gain 1: green sets the level, and exposure levers change the level), each drawn
log-uniformly in its range.

The default ranges (:data:`DEFAULT_RED_GAIN_RANGE`, :data:`DEFAULT_BLUE_GAIN_RANGE`) span
what real colour responses do relative to the benchmark's Nikon D3200. The D65 neutral of
each XYZ -> camera matrix below (``M @ XYZ_D65``, green = 1) was divided by the D3200's
(``R/G 0.424, B/G 0.876``); matrices from LibRaw ``src/tables/colordata.cpp`` (commit
e419de08), the first two those of ``scenes/sensors/``:

============================  ======  ======  ==========  ==========
camera (LibRaw entry)          R/G     B/G     g_R vs D3200 g_B vs D3200
============================  ======  ======  ==========  ==========
Nikon D3200 (nikon-d3200)      0.424   0.876   1.000       1.000
RPi IMX219 (onsemi-ar0132at)   0.489   0.655   1.153       0.747
Canon EOS 5D Mark II           0.389   0.721   0.916       0.822
Canon EOS 80D                  0.501   0.667   1.182       0.761
Nikon D700                     0.452   0.838   1.065       0.956
Nikon D750                     0.459   0.819   1.083       0.934
Olympus E-M10                  0.434   0.631   1.023       0.720
Panasonic DMC-GH4              0.386   0.602   0.910       0.687
Sony ILCE-7M3                  0.374   0.742   0.883       0.847
GoPro HERO5 Black              0.469   0.681   1.106       0.777
Samsung Galaxy S7              0.444   0.633   1.048       0.723
============================  ======  ======  ==========  ==========

So ``g_R`` spans 0.88-1.18 (2^-0.18 .. 2^+0.24) and ``g_B`` 0.69-1.00 (2^-0.54 .. 2^0):
the D3200 has the highest B/G of the set. A camera met in use may lie on either side of
the training camera, so each default range is the largest of those deviations in stops,
made symmetric around 1: ``g_R`` in ``2^+-0.25`` = [0.84, 1.19], ``g_B`` in ``2^+-0.55`` =
[0.68, 1.46]. (LibRaw's "RPi OV5647" matrix, marked DJC, gives R/G 0.756, 1.78 times the
D3200's, far beyond every other camera here; it is left out of the default. Widen the
ranges with ``--gain-red-max`` etc. to cover such sensors.)

Clipping: a site at or above white (normalised value >= 1: saturated, its true value
unknown) stays at white; every other site becomes ``min(g x, 1)``, so a gain above 1
clips at white as the sensor would. Values are requantised to the stored step
``1 / level_span``. The Bayer phase is kept (gains go to the packed planes R, G1, G2, B,
unpacked again), boxes are unchanged and so is the camera vector (the settings did not
change, the colour response did).

What stays approximate: the noise is scaled with the signal (a real sensor whose red
sites respond ``g`` times as strongly collects ``g`` times the electrons, so its relative
shot noise would be ``1 / sqrt(g)`` times, not the same); the colour response differs
between cameras in more than the neutral's ratios (the full 3 x 3 matrix: saturated
colours move differently). ``rgb`` renditions are display-referred and pass unchanged.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ..errors import InputError
from .bayer import pack_rggb, unpack_rggb
from .sample import ItemSample

#: Default range of the red-site gain (module doc: the LibRaw matrices' spread).
DEFAULT_RED_GAIN_RANGE = (0.84, 1.19)
#: Default range of the blue-site gain.
DEFAULT_BLUE_GAIN_RANGE = (0.68, 1.46)


def gain_planes(planes: torch.Tensor, red_gain: float, blue_gain: float,
                level_span: float) -> torch.Tensor:
    """``4 x h x w`` normalised packed planes (R, G1, G2, B) with the red and blue planes
    multiplied by their gains, clipped at white (saturated sites stay at white) and
    requantised to ``1 / level_span``; the green planes are returned unchanged.

    >>> p = torch.tensor([0.5, 0.5, 0.5, 0.9]).view(4, 1, 1)
    >>> gain_planes(p, 1.5, 1.2, 4.0).flatten().tolist()
    [0.75, 0.5, 0.5, 1.0]
    """
    x = planes.to(torch.float32)
    out = x.clone()  # the green planes stay as they are, to the bit
    for k, gain in ((0, float(red_gain)), (3, float(blue_gain))):
        y = torch.round(x[k] * gain * float(level_span)) / float(level_span)
        out[k] = torch.where(x[k] >= 1.0, torch.ones_like(y), y.clamp_max(1.0))
    return out


def apply_channel_gains(sample: ItemSample, red_gain: float, blue_gain: float) -> ItemSample:
    """``sample`` (``mosaic`` or ``packed``) with its red and blue sites' linear signal
    multiplied by ``red_gain`` and ``blue_gain``; camera vector and target unchanged."""
    if sample.representation == "rgb":
        raise InputError("rgb renditions are display-referred; channel gains apply to raw")
    for name, v in (("red", red_gain), ("blue", blue_gain)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"channel gain ({name}) must be a positive finite number, got {v}")
    packed = sample.representation == "packed"
    planes = sample.image if packed else pack_rggb(sample.image[0])
    out = gain_planes(planes, red_gain, blue_gain, sample.level_span)
    image = out if packed else unpack_rggb(out).unsqueeze(0)
    return sample.replace(image=image.contiguous())


def log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """One draw, uniform in ``log(lo) .. log(hi)`` (``lo`` when they are equal)."""
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


class RandomChannelGain:
    """With probability ``probability``, multiply the red sites' signal by ``g_R`` and the
    blue sites' by ``g_B``, each log-uniform in its range (module doc). Draws, in order:
    the coin, ``g_R``, ``g_B`` (always all three, so one item's later draws do not depend on
    the coin). ``rgb`` images pass unchanged."""

    takes_sample = True
    needs_masks = False

    def __init__(self, probability: float = 0.5,
                 red_range: tuple[float, float] = DEFAULT_RED_GAIN_RANGE,
                 blue_range: tuple[float, float] = DEFAULT_BLUE_GAIN_RANGE) -> None:
        if not 0.0 <= probability <= 1.0:
            raise InputError(f"channel gain probability must be in [0, 1], got {probability}")
        for name, (lo, hi) in (("red", red_range), ("blue", blue_range)):
            if not (0 < lo <= hi and math.isfinite(hi)):
                raise InputError(f"channel gain range ({name}) must be 0 < min <= max, got "
                                 f"{lo} to {hi}")
        self.probability = float(probability)
        self.red_range = (float(red_range[0]), float(red_range[1]))
        self.blue_range = (float(blue_range[0]), float(blue_range[1]))

    def __call__(self, sample: ItemSample, *, rng: np.random.Generator, items=None
                 ) -> ItemSample:
        coin = rng.random()
        red = log_uniform(rng, *self.red_range)
        blue = log_uniform(rng, *self.blue_range)
        if coin >= self.probability or sample.representation == "rgb":
            return sample
        return apply_channel_gains(sample, red, blue)

    def __repr__(self) -> str:
        return (f"RandomChannelGain(p={self.probability}, red {self.red_range[0]}-"
                f"{self.red_range[1]}, blue {self.blue_range[0]}-{self.blue_range[1]})")


__all__ = ["DEFAULT_BLUE_GAIN_RANGE", "DEFAULT_RED_GAIN_RANGE", "RandomChannelGain",
           "apply_channel_gains", "gain_planes", "log_uniform"]
