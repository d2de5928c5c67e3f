"""torchvision's Faster R-CNN with the camera settings as an explicit forward argument.

:class:`ConditionedFasterRCNN` is ``torchvision.models.detection.FasterRCNN`` (same
modules, same parameter names, same state dict) whose :meth:`~ConditionedFasterRCNN.forward`
takes the batch's camera settings beside the images and hands them to the backbone
(:class:`detector.model.backbone.ConditionedBackbone`) as an argument. Nothing is stored on
a module between calls, so the model is re-entrant and traces, exports (ONNX) and wraps
(``DistributedDataParallel``) like any pure module.

``forward`` follows ``GeneralizedRCNN.forward`` of torchvision 0.29 step by step (target
checks, transform, degenerate-box check, backbone, RPN, box head, postprocess); the only
change is the ``cameras`` argument of the backbone call.
"""

from __future__ import annotations

from collections import OrderedDict

import torch
from torch import Tensor
from torchvision.models.detection import FasterRCNN


def check_training_targets(targets: list[dict[str, Tensor]] | None) -> None:
    """torchvision's checks of training targets (``boxes`` ``N x 4`` tensors, xyxy)."""
    if targets is None:
        torch._assert(False, "targets should not be none when in training mode")
        return
    for target in targets:
        boxes = target["boxes"]
        if isinstance(boxes, Tensor):
            torch._assert(len(boxes.shape) == 2 and boxes.shape[-1] == 4,
                          f"Expected target boxes to be a tensor of shape [N, 4], "
                          f"got {boxes.shape}.")
        else:
            torch._assert(False, f"Expected target boxes to be of type Tensor, got {type(boxes)}.")


def check_degenerate_boxes(targets: list[dict[str, Tensor]] | None) -> None:
    """Every box (after the transform) must have positive width and height."""
    if targets is None:
        return
    for target_idx, target in enumerate(targets):
        boxes = target["boxes"]
        degenerate_boxes = boxes[:, 2:] <= boxes[:, :2]
        if degenerate_boxes.any():
            bb_idx = torch.where(degenerate_boxes.any(dim=1))[0][0]
            degen_bb: list[float] = boxes[bb_idx].tolist()
            torch._assert(False, "All bounding boxes should have positive height and width."
                          f" Found invalid box {degen_bb} for target at index {target_idx}.")


class ConditionedFasterRCNN(FasterRCNN):
    """``FasterRCNN`` whose forward passes ``cameras`` (``B x 4`` or ``None``) to the backbone.

    ``forward(images: list[C x H x W], targets=None, cameras=None)``: losses
    (``dict[str, Tensor]``) in training mode, detections (``list[dict]`` of ``boxes`` K x 4
    xyxy in the input image's pixels, ``labels`` K, ``scores`` K) otherwise.
    """

    def forward(self, images: list[Tensor], targets: list[dict[str, Tensor]] | None = None,
                cameras: Tensor | None = None):
        if self.training:
            check_training_targets(targets)
        original_image_sizes: list[tuple[int, int]] = []
        for img in images:
            val = img.shape[-2:]
            torch._assert(len(val) == 2, "expecting the last two dimensions of the Tensor to "
                          f"be H and W instead got {img.shape[-2:]}")
            original_image_sizes.append((val[0], val[1]))
        image_list, targets = self.transform(images, targets)
        check_degenerate_boxes(targets)
        features = self.backbone(image_list.tensors, cameras)
        if isinstance(features, Tensor):
            features = OrderedDict([("0", features)])
        proposals, proposal_losses = self.rpn(image_list, features, targets)
        detections, detector_losses = self.roi_heads(features, proposals,
                                                     image_list.image_sizes, targets)
        detections = self.transform.postprocess(detections, image_list.image_sizes,
                                                original_image_sizes)
        if self.training:
            losses: dict[str, Tensor] = {}
            losses.update(detector_losses)
            losses.update(proposal_losses)
            return losses
        return detections


__all__ = ["ConditionedFasterRCNN", "check_training_targets", "check_degenerate_boxes"]
