"""One training item with what the physical augmentations need beside its pixels.

:class:`ItemSample` is what :class:`detector.data.dataset.RawDetectionDataset` hands to a
sample-level transform (one with ``takes_sample = True``, e.g. the pipeline of
:func:`detector.data.recipe.train_transforms` with ``paste`` or ``reexpose``): the image and
target as the dataset returns them, plus the capture's camera settings, its DNG noise
profile, its level span, and (on request) its instance mask.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import torch

from ..errors import InputError


@dataclass
class ItemSample:
    """One item, as a sample-level transform sees it.

    - ``image``: ``C x H x W`` in ``representation`` (normalised raw, or rgb in [0, 1]);
    - ``target``: torchvision target, boxes ``[x1, y1, x2, y2]`` in the image's pixels;
    - ``camera``: float64 ``[4]`` ``iso, exposure_time_s, f_number, focal_length_mm``;
    - ``noise_profile``: the DNG NoiseProfile ``(S_R, O_R, S_G, O_G, S_B, O_B)``: variance
      ``S x + O`` of the normalised value ``x`` per CFA colour, or ``None``;
    - ``level_span``: ``white_level - black_level`` in stored units (one stored step is
      ``1 / level_span`` of the normalised range);
    - ``clip``: whether the dataset clips normalised values to [0, 1];
    - ``mask``: ``H_m x W_m`` uint16 instance ids at mosaic resolution (``2 h x 2 w`` for
      ``packed``), 0 where no labelled object; ``object_ids``: int64 ``[N]``, the mask id
      of each box (0: none). Both ``None`` when not loaded or not available.
    """

    index: int
    image: torch.Tensor
    target: dict
    camera: np.ndarray
    representation: str
    noise_profile: tuple[float, ...] | None
    level_span: float
    clip: bool = True
    mask: np.ndarray | None = None
    object_ids: np.ndarray | None = None

    def replace(self, **changes: Any) -> "ItemSample":
        return dataclasses.replace(self, **changes)


def parse_noise_profile(value: Any, where: str) -> tuple[float, ...] | None:
    """A meta file's ``dng.noise_profile`` as 6 floats (S, O per R, G, B), ``None`` when
    absent; a malformed one is an :class:`InputError` naming ``where``."""
    if value is None:
        return None
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{where}: dng.noise_profile must be 6 numbers (S, O for R, G, B), "
                         f"got {value!r}") from None
    if len(vals) != 6 or not all(np.isfinite(vals)) or min(vals) < 0:
        raise InputError(f"{where}: dng.noise_profile must be 6 finite non-negative numbers "
                         f"(S, O for R, G, B), got {list(value)!r}")
    return vals


def plane_noise(profile: Sequence[float]) -> tuple[torch.Tensor, torch.Tensor]:
    """``(S, O)``, each float32 ``[4, 1, 1]`` for the packed planes R, G1, G2, B.

    >>> s, o = plane_noise([1, 2, 3, 4, 5, 6])
    >>> s.flatten().tolist(), o.flatten().tolist()
    ([1.0, 3.0, 3.0, 5.0], [2.0, 4.0, 4.0, 6.0])
    """
    sr, orr, sg, og, sb, ob = (float(v) for v in profile)
    s = torch.tensor([sr, sg, sg, sb], dtype=torch.float32).view(4, 1, 1)
    o = torch.tensor([orr, og, og, ob], dtype=torch.float32).view(4, 1, 1)
    return s, o


__all__ = ["ItemSample", "parse_noise_profile", "plane_noise"]
