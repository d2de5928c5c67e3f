"""Difficult boxes as ignore regions in both of Faster R-CNN's samplers.

PASCAL VOC marks some objects ``difficult`` (tiny, mostly hidden): evaluation neither
rewards nor punishes detections of them. Training has to match that policy. Dropping the
boxes from the targets would make every anchor and proposal on them a *negative*, teaching
the model to call real objects background; so they stay in the targets, flagged by the
target's ``iscrowd`` (1 = difficult), and:

- :class:`IgnoreAwareRPN`: anchors that would be background (below the RPN's negative IoU
  threshold with every real box) but overlap a difficult box with IoU >= that same
  threshold are neither positive nor negative (label -1, never sampled);
- :class:`IgnoreAwareRoIHeads`: the same for proposals, with the box head's background
  threshold; difficult boxes are not added to the proposals and give no regression target.

Real (non-difficult) boxes are matched exactly as torchvision does; with no difficult box in
a batch both classes compute what torchvision's ``RegionProposalNetwork`` and ``RoIHeads``
compute. Targets without ``iscrowd`` are all real. Targets with a ``sampling_seed`` get
their anchors and proposals drawn per image from that seed (:mod:`.sampling`).

Box format: ``[x1, y1, x2, y2]`` in input pixels (torchvision's).
"""

from __future__ import annotations

import torch
from torch import Tensor
from torchvision.models.detection.roi_heads import RoIHeads
from torchvision.models.detection.rpn import RegionProposalNetwork
from torchvision.ops import box_iou

from .sampling import BOX_STAGE, RPN_STAGE, preselect_batch


def split_targets(targets: list[dict[str, Tensor]]) -> tuple[list[dict[str, Tensor]], list[Tensor]]:
    """``(targets with real boxes only, difficult boxes N_i x 4 per image)``.

    >>> t = {"boxes": torch.tensor([[0., 0, 4, 4], [1, 1, 3, 3]]), "labels": torch.tensor([1, 2]),
    ...      "iscrowd": torch.tensor([0, 1])}
    >>> real, ignore = split_targets([t])
    >>> real[0]["labels"].tolist(), ignore[0].tolist()
    ([1], [[1.0, 1.0, 3.0, 3.0]])
    """
    real, ignored = [], []
    for t in targets:
        crowd = t.get("iscrowd")
        boxes = t["boxes"]
        if crowd is None:
            real.append(t)
            ignored.append(boxes.new_zeros((0, 4)))
            continue
        keep = crowd == 0
        n = len(keep)
        real.append({k: (v[keep] if isinstance(v, Tensor) and v.ndim >= 1 and len(v) == n else v)
                     for k, v in t.items()})
        ignored.append(boxes[~keep])
    return real, ignored


def ignore_mask(candidates: Tensor, ignore_boxes: Tensor, iou_threshold: float) -> Tensor:
    """Boolean mask of ``candidates`` (``M x 4``) whose IoU with any ignore box is >= the threshold.

    >>> ignore_mask(torch.tensor([[0., 0, 2, 2], [5, 5, 7, 7]]), torch.tensor([[0., 0, 2, 3]]), 0.5)
    tensor([ True, False])
    """
    if ignore_boxes.numel() == 0 or candidates.numel() == 0:
        return torch.zeros(candidates.shape[0], dtype=torch.bool, device=candidates.device)
    iou = box_iou(ignore_boxes.to(candidates.dtype), candidates)
    return iou.max(dim=0).values >= iou_threshold


class IgnoreAwareRPN(RegionProposalNetwork):
    """torchvision's RPN whose anchor sampler skips anchors on difficult boxes."""

    def assign_targets_to_anchors(self, anchors: list[Tensor], targets: list[dict[str, Tensor]]
                                  ) -> tuple[list[Tensor], list[Tensor]]:
        real, ignored = split_targets(targets)
        labels, matched = super().assign_targets_to_anchors(anchors, real)
        threshold = float(self.proposal_matcher.low_threshold)
        for lab, anc, ign in zip(labels, anchors, ignored):
            if ign.numel():
                lab[(lab == 0) & ignore_mask(anc, ign, threshold)] = -1.0
        labels = preselect_batch(labels, targets, RPN_STAGE, self.fg_bg_sampler)
        return labels, matched


class IgnoreAwareRoIHeads(RoIHeads):
    """torchvision's box head whose proposal sampler skips proposals on difficult boxes."""

    def select_training_samples(self, proposals, targets):
        self.check_targets(targets)
        if targets is None:
            raise ValueError("targets should not be None")
        real, ignored = split_targets(targets)
        dtype, device = proposals[0].dtype, proposals[0].device
        gt_boxes = [t["boxes"].to(dtype) for t in real]
        gt_labels = [t["labels"] for t in real]
        proposals = self.add_gt_proposals(proposals, gt_boxes)
        matched_idxs, labels = self.assign_targets_to_proposals(proposals, gt_boxes, gt_labels)
        threshold = float(self.proposal_matcher.low_threshold)
        for lab, props, ign in zip(labels, proposals, ignored):
            if ign.numel():
                lab[(lab == 0) & ignore_mask(props, ign, threshold)] = -1
        labels = preselect_batch(labels, targets, BOX_STAGE, self.fg_bg_sampler)
        sampled = self.subsample(labels)
        matched_gt_boxes = []
        for i, inds in enumerate(sampled):
            proposals[i] = proposals[i][inds]
            labels[i] = labels[i][inds]
            matched_idxs[i] = matched_idxs[i][inds]
            boxes = gt_boxes[i]
            if boxes.numel() == 0:
                boxes = torch.zeros((1, 4), dtype=dtype, device=device)
            matched_gt_boxes.append(boxes[matched_idxs[i]])
        regression_targets = self.box_coder.encode(matched_gt_boxes, proposals)
        return proposals, matched_idxs, labels, regression_targets


def make_ignore_aware(frcnn) -> None:
    """Turn a built torchvision ``FasterRCNN``'s RPN and box head into the ignore-aware ones
    in place (same modules, same weights: only the samplers' behaviour changes)."""
    frcnn.rpn.__class__ = IgnoreAwareRPN
    frcnn.roi_heads.__class__ = IgnoreAwareRoIHeads


__all__ = ["IgnoreAwareRPN", "IgnoreAwareRoIHeads", "split_targets", "ignore_mask",
           "make_ignore_aware"]
