"""The detector: torchvision's Faster R-CNN with camera settings travelling beside the images.

:class:`Detector` holds a :class:`~detector.model.faster_rcnn.ConditionedFasterRCNN`
(torchvision's ``FasterRCNN``, same modules and state dict) whose backbone is a
:class:`~detector.model.backbone.ConditionedBackbone`. Its forward takes the camera settings
of the batch as a second argument and passes them down as an argument
(``frcnn(images, targets, cameras)`` -> ``backbone(x, cameras)``): no module state, so the
model is re-entrant and wraps, traces and exports as a pure module. ``targets`` stay what
torchvision expects (and are absent at inference).

Inputs:
    images: list of ``C x H x W`` float tensors in [0, 1] (C = 3 rgb, 1 mosaic, 4 packed);
        sizes may differ within a batch. Raw models apply their per-image level
        normalisation (``input_level_percentile``, when set) and their ``input_transform``
        (:mod:`.input_transform`) first, then torchvision's normalisation.
    cameras: ``B x 4`` PHYSICAL settings (``iso``, ``exposure_time_s``, ``f_number``,
        ``focal_length_mm``), one row per image; needed by ``raw-cam``, ignored by the others.
    targets: list of ``{"boxes": N x 4 float (x1, y1, x2, y2 in the image's pixels),
        "labels": N int64 (1 car, 2 person, 3 bicycle)}``.

Outputs, one type per mode (torchvision's convention, kept in one place):
    :meth:`Detector.compute_losses` (training mode): ``dict[str, Tensor]`` of the four
        scalar losses (``loss_classifier``, ``loss_box_reg``, ``loss_objectness``,
        ``loss_rpn_box_reg``).
    :meth:`Detector.detect` (evaluation mode, no gradients): a list of
        ``{"boxes": K x 4 xyxy, "labels": K int64, "scores": K float}``, one per image.
    Training, evaluation and prediction code calls these two methods only; ``forward``
    itself follows torchvision (losses when ``self.training``, detections otherwise).
"""

from __future__ import annotations

from typing import Any, Sequence

import torch
from torch import Tensor, nn

from ..data.camera import CameraStats
from .input_transform import model_input

_INPUT_NAMES = {3: "3-channel RGB", 1: "1-channel raw mosaic", 4: "4-channel packed raw"}


def _no_resize_transform_class():
    from torchvision.models.detection.transform import GeneralizedRCNNTransform

    class NoResizeTransform(GeneralizedRCNNTransform):
        """Normalise and batch (zero padding to a multiple of 32), never resample.

        Resampling a Bayer mosaic mixes its colours, so raw models see each frame at its own
        size; the padding lies to the right and below, so the CFA phase is kept.
        """

        def resize(self, image: Tensor, target: dict[str, Tensor] | None = None):
            return image, target

        def __repr__(self) -> str:
            return (f"NoResizeTransform(Normalize(mean={self.image_mean}, std={self.image_std}),"
                    f" no resampling, size_divisible={self.size_divisible})")

    return NoResizeTransform


def no_resize_transform(image_mean: Sequence[float], image_std: Sequence[float],
                        size_divisible: int = 32) -> nn.Module:
    """A ``GeneralizedRCNNTransform`` that normalises and pads but never resamples."""
    cls = _no_resize_transform_class()
    return cls(min_size=1, max_size=1, image_mean=list(image_mean), image_std=list(image_std),
               size_divisible=size_divisible)


class Detector(nn.Module):
    """Faster R-CNN (``frcnn``) plus the bookkeeping that makes a checkpoint self-contained.

    Args:
        frcnn: a ``ConditionedFasterRCNN`` whose backbone is a ``ConditionedBackbone``.
        config: the resolved :class:`~detector.model.ModelConfig` as a plain dict.
        camera_stats: the camera normalisation (also inside the encoder's buffers).
    """

    def __init__(self, frcnn: nn.Module, *, config: dict[str, Any],
                 camera_stats: CameraStats | None) -> None:
        super().__init__()
        self.frcnn = frcnn
        self.config = dict(config)
        self.kind: str = config["kind"]
        self.representation: str = config["representation"]
        self.in_channels: int = int(config["in_channels"])
        self.camera_stats = camera_stats

    @property
    def uses_camera(self) -> bool:
        return self.frcnn.backbone.encoder is not None

    def _check(self, images: Sequence[Tensor], cameras) -> Tensor | None:
        if len(images) == 0:
            raise ValueError("no images given")
        for img in images:
            if img.ndim != 3 or img.shape[0] != self.in_channels:
                got = _INPUT_NAMES.get(img.shape[0], f"{img.shape[0]}-channel") \
                    if img.ndim == 3 else f"{img.ndim}-d"
                want = _INPUT_NAMES.get(self.in_channels, f"{self.in_channels}-channel")
                raise ValueError(f"this {self.kind} model takes {want} images "
                                 f"(representation {self.representation!r}); got {got} input "
                                 f"of shape {tuple(img.shape)}")
        if cameras is None:
            if self.uses_camera:
                raise ValueError("a raw-cam model needs the camera settings (B x 4) of the batch")
            return None
        cameras = torch.as_tensor(cameras, dtype=torch.float32)
        if cameras.ndim != 2 or cameras.shape != (len(images), 4):
            raise ValueError(f"cameras must be {len(images)} x 4 (one row per image), got "
                             f"{tuple(cameras.shape)}")
        return cameras

    def forward(self, images: Sequence[Tensor], cameras: Tensor | None = None,
                targets: list[dict[str, Tensor]] | None = None):
        """torchvision's contract: losses dict when training, detections list otherwise."""
        cams = self._check(images, cameras)
        transform = self.config.get("input_transform", "linear")
        level = self.config.get("input_level_percentile")
        if transform != "linear" or level is not None:
            images = [model_input(im, transform, level) for im in images]
        return self.frcnn(list(images), targets, cams if self.uses_camera else None)

    def compute_losses(self, images: Sequence[Tensor], cameras: Tensor | None,
                       targets: list[dict[str, Tensor]]) -> dict[str, Tensor]:
        """Training losses (the model must be in training mode)."""
        if not self.training:
            raise RuntimeError("compute_losses needs the model in training mode (model.train())")
        out = self(images, cameras, targets)
        assert isinstance(out, dict)
        return out

    @torch.no_grad()
    def detect(self, images: Sequence[Tensor], cameras: Tensor | None = None
               ) -> list[dict[str, Tensor]]:
        """Detections per image, computed in evaluation mode (the mode is restored after)."""
        was_training = self.training
        self.eval()
        try:
            out = self(images, cameras)
        finally:
            self.train(was_training)
        assert isinstance(out, list)
        return out
