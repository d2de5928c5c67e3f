"""Models: ``build_model("rgb" | "raw" | "raw-cam", ...)`` -> :class:`~.detector.Detector`.

- ``rgb``: torchvision Faster R-CNN (ResNet-50 + FPN by default) on 3-channel sRGB.
- ``raw``: the same on the raw mosaic (``representation="mosaic"``, 1 channel) or the packed
  RGGB planes (``"packed"``, 4 channels). The stem takes these channels directly (a
  3-channel copy of the mosaic only with ``stem="replicate"``), stays trainable, and the
  frame is never resampled (only padded to a multiple of 32).
- ``raw-cam``: ``raw`` plus the paper's camera branch
  (:mod:`detector.model.camera_encoder`) gating every FPN level (:mod:`.backbone`). It
  starts equal to ``raw``: built with the same seed, the shared weights are identical and so
  are the outputs.

All kinds feed images at their own size by default (torchvision would upscale a 400 x 600
frame to 800 x 1200); ``rgb`` may opt into torchvision's resizing with ``min_size`` and
``max_size``. Weights are random unless ``backbone_weights`` names a local state dict.

Normalisation in the backbone (``norm``): GroupNorm when training from random weights
(batch statistics of 4 images are too noisy for BatchNorm, and GN behaves the same in
training and evaluation; He, Girshick and Dollar, "Rethinking ImageNet Pre-training", train
detectors from scratch with GN), FrozenBatchNorm with pretrained weights (torchvision's
choice); ``norm="batch"`` gives torchvision's random-init default.

>>> cfg = ModelConfig(kind="raw", backbone="resnet18")
>>> cfg.representation, cfg.in_channels, cfg.norm
('mosaic', 1, 'group')
>>> ModelConfig(kind="raw", min_size=400)
Traceback (most recent call last):
...
ValueError: min_size/max_size resample the input; raw models never resample (it mixes Bayer colours)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..data.camera import CameraStats
from .input_transform import INPUT_TRANSFORMS, check_level_percentile
from .kinds import DEFAULT_KIND, KINDS, MODEL_KINDS, KindSpec, kind_spec

REPRESENTATIONS = {name: spec.representations for name, spec in KINDS.items()}
IN_CHANNELS = {"rgb": 3, "mosaic": 1, "packed": 4}
BACKBONES = ("resnet50", "resnet18", "mobilenet_v3")
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


@dataclass(frozen=True)
class ModelConfig:
    """Everything needed to rebuild a model (saved in runs and checkpoints).

    Validated at construction (a clear ``ValueError`` for a bad setting).
    """

    kind: str
    backbone: str = "resnet50"
    num_classes: int = 4                      # background + car, person, bicycle
    representation: str | None = None         # rgb | mosaic | packed; None = the kind's first
    gate: str = "multiply"                    # raw-cam: multiply (paper) | film
    attention: bool = True                    # raw-cam: the paper's self-attention
    encoder_hidden: int = 256                 # raw-cam: width of the first FC layer
    norm: str | None = None                   # batch | frozen | group (None: group; frozen
                                              # with pretrained weights)
    trainable_layers: int | None = None       # None = all (random init) / 3 (given weights)
    stem: str = "direct"                      # direct | replicate (1-channel mosaic copied to 3)
    input_transform: str = "linear"           # raw kinds: linear | sqrt (see .detector)
    input_level_percentile: float | None = None  # raw kinds: divide each image by this
                                              # percentile of its values (.input_transform)
    pretrained_backbone: bool = False         # set by build_model when weights were loaded
    image_mean: tuple[float, ...] | None = None
    image_std: tuple[float, ...] | None = None
    min_size: int | None = None               # rgb only: torchvision resizing
    max_size: int | None = None
    size_divisible: int = 32
    fpn_channels: int = 256                   # width of every FPN level (ResNets; 256 = paper)
    anchor_sizes: tuple[tuple[int, ...], ...] | None = None
    aspect_ratios: tuple[float, ...] = (0.5, 1.0, 2.0)
    rpn_batch_size_per_image: int = 256
    rpn_pre_nms_top_n_train: int = 2000
    rpn_post_nms_top_n_train: int = 2000
    rpn_pre_nms_top_n_test: int = 1000
    rpn_post_nms_top_n_test: int = 1000
    box_batch_size_per_image: int = 512
    box_head_width: int = 1024
    box_score_thresh: float = 0.05
    box_nms_thresh: float = 0.5
    box_detections_per_img: int = 100
    in_channels: int = field(init=False)

    def __post_init__(self) -> None:
        def set_(k: str, v: Any) -> None:  # the dataclass is frozen
            object.__setattr__(self, k, v)

        if self.kind not in MODEL_KINDS:
            raise ValueError(f"kind must be one of {MODEL_KINDS}, got {self.kind!r}")
        if self.backbone not in BACKBONES:
            raise ValueError(f"backbone must be one of {BACKBONES}, got {self.backbone!r}")
        allowed = REPRESENTATIONS[self.kind]
        if self.representation is None:
            set_("representation", allowed[0])
        if self.representation not in allowed:
            raise ValueError(f"a {self.kind} model takes representation {' or '.join(allowed)}, "
                             f"got {self.representation!r}")
        set_("in_channels", IN_CHANNELS[self.representation])
        if self.num_classes < 2:
            raise ValueError("num_classes counts the background too: at least 2")
        if self.gate not in ("multiply", "film"):
            raise ValueError(f"gate must be 'multiply' or 'film', got {self.gate!r}")
        if self.norm is None:
            set_("norm", "frozen" if self.pretrained_backbone else "group")
        if self.norm not in ("batch", "frozen", "group"):
            raise ValueError(f"norm must be batch, frozen or group, got {self.norm!r}")
        if self.input_transform not in INPUT_TRANSFORMS:
            raise ValueError(f"input_transform must be one of {INPUT_TRANSFORMS}, got "
                             f"{self.input_transform!r}")
        spec = KINDS[self.kind]
        check_level_percentile(self.input_level_percentile)
        if self.input_level_percentile is not None:
            set_("input_level_percentile", float(self.input_level_percentile))
            if not spec.raw_input:
                raise ValueError("input_level_percentile applies to raw input; rgb renditions "
                                 "are already exposed for display")
        if not spec.raw_input and self.input_transform != "linear":
            raise ValueError("input_transform applies to raw input; rgb renditions are "
                             "already gamma-encoded")
        if self.stem not in ("direct", "replicate"):
            raise ValueError(f"stem must be 'direct' or 'replicate', got {self.stem!r}")
        if self.stem == "replicate" and self.representation != "mosaic":
            raise ValueError("stem='replicate' copies a 1-channel mosaic to 3 channels; "
                             f"it does not apply to {self.representation!r} input")
        if spec.raw_input and (self.min_size is not None or self.max_size is not None):
            raise ValueError("min_size/max_size resample the input; raw models never resample "
                             "(it mixes Bayer colours)")
        if (self.min_size is None) != (self.max_size is None):
            raise ValueError("give both min_size and max_size (or neither: no resizing)")
        n = self.in_channels
        if self.image_mean is None:
            set_("image_mean", (0.5,) * n if spec.raw_input else IMAGENET_MEAN)
        if self.image_std is None:
            set_("image_std", (0.5,) * n if spec.raw_input else IMAGENET_STD)
        set_("image_mean", tuple(float(v) for v in self.image_mean))
        set_("image_std", tuple(float(v) for v in self.image_std))
        if len(self.image_mean) != n or len(self.image_std) != n or min(self.image_std) <= 0:
            raise ValueError(f"image_mean/image_std need {n} values (stds positive) for "
                             f"{self.representation} input")
        if self.fpn_channels != 256 and self.backbone == "mobilenet_v3":
            raise ValueError("fpn_channels applies to the ResNet backbones (MobileNetV3's FPN "
                             "is 256 wide)")
        if self.anchor_sizes is not None:
            set_("anchor_sizes", tuple(tuple(float(s) for s in lvl) for lvl in self.anchor_sizes))
        set_("aspect_ratios", tuple(float(a) for a in self.aspect_ratios))
        for name in ("rpn_batch_size_per_image", "box_batch_size_per_image", "box_head_width",
                     "box_detections_per_img", "encoder_hidden", "size_divisible",
                     "fpn_channels"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive integer")

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        for k in ("image_mean", "image_std", "aspect_ratios"):
            d[k] = list(d[k])
        if d["anchor_sizes"] is not None:
            d["anchor_sizes"] = [list(s) for s in d["anchor_sizes"]]
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ModelConfig":
        names = {f.name for f in dataclasses.fields(cls) if f.init}
        unknown = sorted(set(d) - names - {"in_channels"})
        if unknown:
            raise ValueError(f"unknown model settings: {', '.join(unknown)}")
        return cls(**{k: v for k, v in d.items() if k in names})


def build_model(kind: str, *, backbone: str = "resnet50", num_classes: int = 4,
                representation: str | None = None, camera_stats: CameraStats | None = None,
                gate: str = "multiply", attention: bool = True,
                backbone_weights: str | Path | None = None, **knobs: Any):
    """Build a :class:`~.detector.Detector` of the given kind.

    Args:
        kind: one of :data:`.kinds.KINDS` (``rgb`` | ``raw`` | ``raw-cam``).
        backbone: ``resnet50`` (the paper's) | ``resnet18`` | ``mobilenet_v3``.
        num_classes: including background (4: background, car, person, bicycle).
        representation: ``rgb`` for rgb; ``mosaic`` (default) or ``packed`` for raw kinds.
        camera_stats: the training split's camera normalisation (raw-cam; ``None`` = identity,
            the log-space values unstandardised).
        gate, attention: the camera branch's ablations (see :mod:`.camera_encoder`).
        backbone_weights: a local state dict for the backbone trunk (``weights_only`` load,
            a clear :class:`~detector.errors.InputError` when it does not fit).
        knobs: any other :class:`ModelConfig` field (CPU scale: ``box_batch_size_per_image``,
            ``box_head_width``, ``anchor_sizes``; ``min_size``/``max_size`` for rgb only...).
    """
    cfg = ModelConfig(kind=kind, backbone=backbone, num_classes=num_classes,
                      representation=representation, gate=gate, attention=attention,
                      pretrained_backbone=backbone_weights is not None, **knobs)
    return build_from_config(cfg, camera_stats=camera_stats, backbone_weights=backbone_weights)


def build_from_config(cfg: ModelConfig, *, camera_stats: CameraStats | None = None,
                      backbone_weights: str | Path | None = None):
    """Build the model a :class:`ModelConfig` describes (random init unless weights given).

    Modules are created in a fixed order (image branch, RPN, box head, then the camera
    branch), so ``raw`` and ``raw-cam`` built after the same ``torch.manual_seed`` share
    identical weights for their common part.
    """
    from torchvision.models.detection.anchor_utils import AnchorGenerator
    from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
    from torchvision.ops import MultiScaleRoIAlign

    from .backbone import FPN_LEVELS, ConditionedBackbone, build_fpn_backbone, default_anchor_sizes
    from .camera_encoder import CameraEncoder
    from .detector import Detector, no_resize_transform
    from .faster_rcnn import ConditionedFasterRCNN
    from .ignore_regions import make_ignore_aware

    spec = KINDS[cfg.kind]
    trainable = cfg.trainable_layers
    if trainable is None and cfg.pretrained_backbone:
        trainable = 3
    stem_channels = 3 if cfg.stem == "replicate" else cfg.in_channels
    inner = build_fpn_backbone(cfg.backbone, in_channels=stem_channels, norm=cfg.norm,
                               trainable_layers=trainable, weights_path=backbone_weights,
                               train_stem=spec.raw_input, fpn_channels=cfg.fpn_channels)
    levels = FPN_LEVELS[cfg.backbone]
    anchor_sizes = cfg.anchor_sizes or default_anchor_sizes(cfg.backbone)
    if len(anchor_sizes) != levels:
        raise ValueError(f"anchor_sizes needs {levels} levels for {cfg.backbone}, "
                         f"got {len(anchor_sizes)}")
    anchors = AnchorGenerator(anchor_sizes, (cfg.aspect_ratios,) * levels)
    feature_names = [str(i) for i in range(levels - 1)]
    roi_pool = MultiScaleRoIAlign(featmap_names=feature_names, output_size=7, sampling_ratio=2)
    backbone = ConditionedBackbone(inner, encoder=None,
                                   repeat_input=3 if cfg.stem == "replicate" else 1)
    box_head = TwoMLPHead(backbone.out_channels * 7 * 7, cfg.box_head_width)
    box_predictor = FastRCNNPredictor(cfg.box_head_width, cfg.num_classes)
    frcnn = ConditionedFasterRCNN(
        backbone, num_classes=None, rpn_anchor_generator=anchors, box_roi_pool=roi_pool,
        box_head=box_head, box_predictor=box_predictor,
        min_size=cfg.min_size or 800, max_size=cfg.max_size or 1333,
        image_mean=list(cfg.image_mean), image_std=list(cfg.image_std),
        rpn_batch_size_per_image=cfg.rpn_batch_size_per_image,
        rpn_pre_nms_top_n_train=cfg.rpn_pre_nms_top_n_train,
        rpn_post_nms_top_n_train=cfg.rpn_post_nms_top_n_train,
        rpn_pre_nms_top_n_test=cfg.rpn_pre_nms_top_n_test,
        rpn_post_nms_top_n_test=cfg.rpn_post_nms_top_n_test,
        box_batch_size_per_image=cfg.box_batch_size_per_image,
        box_score_thresh=cfg.box_score_thresh, box_nms_thresh=cfg.box_nms_thresh,
        box_detections_per_img=cfg.box_detections_per_img,
    )
    make_ignore_aware(frcnn)
    if cfg.min_size is None:
        frcnn.transform = no_resize_transform(cfg.image_mean, cfg.image_std, cfg.size_divisible)
    stats = camera_stats
    if spec.camera:
        stats = camera_stats or CameraStats.identity()
        backbone.encoder = CameraEncoder(backbone.out_channels, hidden=cfg.encoder_hidden,
                                         attention=cfg.attention, gate=cfg.gate,
                                         camera_mean=stats.mean, camera_std=stats.std)
    return Detector(frcnn, config=cfg.to_dict(), camera_stats=stats)


__all__ = ["ModelConfig", "build_model", "build_from_config", "MODEL_KINDS", "BACKBONES", "KINDS",
           "KindSpec", "kind_spec", "DEFAULT_KIND"]
