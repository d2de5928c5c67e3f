"""Pointwise transforms of the normalised raw value before the network (raw kinds only).

The raw value ``x = (v - black) / (white - black)`` is linear in light. Its shot noise has
variance proportional to ``x`` (Poisson), so a linear input is clean in highlights and
noisy in shadows, and objects in shade sit at a tiny fraction of the range set by the sky.
``sqrt`` (sign-preserving, ``sign(x) * sqrt(|x|)``) is the variance-stabilising transform
of Poisson data (Anscombe's, without its offset): the noise becomes roughly the same at
every brightness, and dark regions get the contrast that a display gamma gives RGB images.
It is pointwise and per photosite: no demosaicing, white balance or colour, so the network
still reads the sensor's mosaic.

>>> import torch
>>> apply_input_transform(torch.tensor([0.0, 0.25, -0.0625, 1.0]), "sqrt").tolist()
[0.0, 0.5, -0.25, 1.0]
>>> apply_input_transform(torch.tensor([0.25]), "linear").tolist()
[0.25]

Per-image level normalisation (``input_level_percentile``, off by default): a sensor met in
use may sit at another raw level than the training camera for the same scene (another
sensitivity, full well, exposure program), so the image is divided by its own robust level
first: the ``p``-th percentile of its values (all sites, every colour together, so the
colour ratios and the mosaic are kept), at least :data:`LEVEL_FLOOR` (one step of a 12-bit
range, so an all-black frame is not blown up), and clipped at :data:`LEVEL_CLIP` times that
level (the few sites above the percentile are light sources and sky). The model's
``input_transform`` and its fitted mean / std then apply to the result. It is one scale
factor per image: the absolute level, which says how much light there was, is gone (the
camera vector of raw-cam still carries the settings).

>>> normalise_level(torch.tensor([0.0, 0.01, 0.02, 0.04, 1.0]), 75.0).tolist()
[0.0, 0.25, 0.5, 1.0, 4.0]
"""

from __future__ import annotations

from typing import Literal

import torch
from torch import Tensor

InputTransform = Literal["linear", "sqrt"]
INPUT_TRANSFORMS = ("linear", "sqrt")
#: Smallest level an image is divided by (one 12-bit step of the normalised range).
LEVEL_FLOOR = 1.0 / 4096.0
#: Normalised values are clipped at this many times the image's level.
LEVEL_CLIP = 4.0


def apply_input_transform(x: Tensor, transform: str) -> Tensor:
    """``x`` (any shape, normalised raw values) under ``transform``."""
    if transform == "linear":
        return x
    if transform == "sqrt":
        return torch.sign(x) * torch.sqrt(torch.abs(x))
    raise ValueError(f"input_transform must be one of {INPUT_TRANSFORMS}, got {transform!r}")


def normalise_level(x: Tensor, percentile: float) -> Tensor:
    """``x`` (one image, any shape) divided by its ``percentile``-th percentile (linear
    interpolation between order statistics, as ``torch.quantile``; at least
    :data:`LEVEL_FLOOR`), clipped at :data:`LEVEL_CLIP`. Sorting instead of
    ``torch.quantile`` keeps it exportable to ONNX with dynamic image sizes."""
    from torch.onnx.operators import shape_as_tensor  # the size as a traced tensor

    flat = x.reshape(-1).sort().values
    last = shape_as_tensor(flat)[0] - 1
    pos = last.to(torch.float32) * (float(percentile) / 100.0)
    lo = torch.floor(pos)
    i = lo.to(torch.int64)
    j = torch.minimum(i + 1, last)
    level = flat[i] + (flat[j] - flat[i]) * (pos - lo)
    return (x / level.clamp_min(LEVEL_FLOOR)).clamp_max(LEVEL_CLIP)


def check_level_percentile(percentile) -> None:
    """``None`` (off) or a number in (0, 100]; else ``ValueError``."""
    if percentile is None:
        return
    if isinstance(percentile, bool) or not isinstance(percentile, (int, float)) \
            or not 0.0 < float(percentile) <= 100.0:
        raise ValueError(f"input_level_percentile must be a number in (0, 100] (or unset), "
                         f"got {percentile!r}")


def model_input(x: Tensor, transform: str = "linear",
                level_percentile: float | None = None) -> Tensor:
    """One image as the network sees it before the mean / std: the per-image level
    normalisation (when ``level_percentile`` is set), then ``transform``."""
    if level_percentile is not None:
        x = normalise_level(x, level_percentile)
    return apply_input_transform(x, transform)


__all__ = ["apply_input_transform", "check_level_percentile", "model_input", "normalise_level",
           "INPUT_TRANSFORMS", "InputTransform", "LEVEL_CLIP", "LEVEL_FLOOR"]
