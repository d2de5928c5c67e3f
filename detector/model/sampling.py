"""Seeded per-image sampling of anchors and proposals for Faster R-CNN's losses.

torchvision's ``BalancedPositiveNegativeSampler`` draws the anchors (RPN) and proposals (box
head) that enter the losses from torch's global RNG, image after image. The draw of one image
then depends on how many numbers the images before it consumed, i.e. on the batch it sits in
and on the process it runs in. Training instead gives every target a ``sampling_seed`` (an
int64 scalar tensor; :func:`sampling_seed` of the run seed, the epoch and the item's position
in the epoch order) and :func:`preselect` draws each image's sample from its own generator,
with torchvision's counts (``batch_size_per_image``, at most ``positive_fraction`` positive).
The unchosen candidates become "ignore" (-1), so torchvision's sampler afterwards takes
exactly the chosen ones. An image's sample is thus the same whatever the batch, the worker
count or the number of processes (``torchrun``); targets without a seed keep torchvision's
global-RNG draw.

>>> labels = torch.tensor([1, 0, 0, 0, 1, -1, 0, 0])
>>> a = preselect(labels, 5, batch_size=4, positive_fraction=0.25)
>>> int((a >= 1).sum()), int((a == 0).sum()), torch.equal(a, preselect(labels, 5, 4, 0.25))
(1, 3, True)
"""

from __future__ import annotations

import torch
from torch import Tensor

SEED_KEY = "sampling_seed"
#: Stage offsets so the RPN's and the box head's draws of one image are independent.
RPN_STAGE, BOX_STAGE = 1, 2


def sampling_seed(seed: int, epoch: int, position: int) -> int:
    """The sampling seed of the item at ``position`` of epoch ``epoch``'s order (< 2**62).

    >>> sampling_seed(0, 0, 0) != sampling_seed(0, 0, 1) != sampling_seed(0, 1, 0)
    True
    """
    return ((int(seed) * 1_000_003 + int(epoch)) * 10_000_019 + int(position)) % (2 ** 62)


def with_sampling_seed(target: dict, seed: int, epoch: int, position: int) -> dict:
    """A copy of ``target`` with the ``sampling_seed`` of its place in the epoch order."""
    out = dict(target)
    out[SEED_KEY] = torch.tensor(sampling_seed(seed, epoch, position), dtype=torch.int64)
    return out


def preselect(labels: Tensor, seed: int, batch_size: int, positive_fraction: float) -> Tensor:
    """``labels`` (1-d: >= 1 positive, 0 negative, -1 ignored) with all but a seeded sample of
    ``batch_size`` candidates (at most ``positive_fraction`` of them positive) set to -1."""
    g = torch.Generator().manual_seed(int(seed))
    positive = torch.where(labels >= 1)[0]
    negative = torch.where(labels == 0)[0]
    num_pos = min(positive.numel(), int(batch_size * positive_fraction))
    num_neg = min(negative.numel(), batch_size - num_pos)
    keep_pos = positive[torch.randperm(positive.numel(), generator=g)[:num_pos].to(labels.device)]
    keep_neg = negative[torch.randperm(negative.numel(), generator=g)[:num_neg].to(labels.device)]
    out = torch.full_like(labels, -1)
    out[keep_pos] = labels[keep_pos]
    out[keep_neg] = 0
    return out


def preselect_batch(labels: list[Tensor], targets: list[dict[str, Tensor]], stage: int,
                    sampler) -> list[Tensor]:
    """:func:`preselect` on every image whose target has a ``sampling_seed`` (``sampler``:
    torchvision's ``BalancedPositiveNegativeSampler`` giving the counts); others unchanged."""
    out = []
    for lab, t in zip(labels, targets):
        seed = t.get(SEED_KEY)
        if seed is None:
            out.append(lab)
            continue
        out.append(preselect(lab, int(seed) * 4 + stage, sampler.batch_size_per_image,
                             sampler.positive_fraction))
    return out


__all__ = ["SEED_KEY", "sampling_seed", "with_sampling_seed", "preselect", "preselect_batch",
           "RPN_STAGE", "BOX_STAGE"]
