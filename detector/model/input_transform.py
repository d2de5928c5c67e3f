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
"""

from __future__ import annotations

from typing import Literal

import torch
from torch import Tensor

InputTransform = Literal["linear", "sqrt"]
INPUT_TRANSFORMS = ("linear", "sqrt")


def apply_input_transform(x: Tensor, transform: str) -> Tensor:
    """``x`` (any shape, normalised raw values) under ``transform``."""
    if transform == "linear":
        return x
    if transform == "sqrt":
        return torch.sign(x) * torch.sqrt(torch.abs(x))
    raise ValueError(f"input_transform must be one of {INPUT_TRANSFORMS}, got {transform!r}")


__all__ = ["apply_input_transform", "INPUT_TRANSFORMS", "InputTransform"]
