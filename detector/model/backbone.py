"""Backbones: a torchvision ``BackboneWithFPN`` with a raw-data stem and camera conditioning.

:func:`build_fpn_backbone` makes the image branch (ResNet-50 + FPN, the paper's; ResNet-18
+ FPN or MobileNetV3-Large + FPN for CPU-scale runs) with a stem that takes the input's own
channels (3 RGB, 1 raw mosaic, 4 packed RGGB planes). :class:`ConditionedBackbone` wraps it
and, when given a :class:`~detector.model.camera_encoder.CameraEncoder`, multiplies every
FPN level (``'0'``, ``'1'``, ..., and ``'pool'``) element-wise by the encoder's ``B x 256``
vector broadcast over height and width (``film``: ``scale * f + shift``).

Shapes: input ``B x C_in x H x W`` (normalised); output an ``OrderedDict`` of
``B x 256 x h_l x w_l`` feature maps, as torchvision's detection models expect.

The camera settings of the batch are an explicit argument of the backbone's forward
(``backbone(x, cameras)``, passed down by
:class:`detector.model.faster_rcnn.ConditionedFasterRCNN`), never module state and never
``targets``.
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path
from typing import Literal

import torch
from torch import Tensor, nn

from ..errors import InputError
from .camera_encoder import CameraEncoder

BackboneName = Literal["resnet50", "resnet18", "mobilenet_v3"]
BACKBONES = ("resnet50", "resnet18", "mobilenet_v3")
NormName = Literal["batch", "frozen", "group"]
NORMS = ("batch", "frozen", "group")

#: Number of FPN levels each backbone returns (including ``'pool'``).
FPN_LEVELS = {"resnet50": 5, "resnet18": 5, "mobilenet_v3": 3}
#: Trainable-layer counts torchvision allows (all layers trainable at the maximum).
MAX_TRAINABLE = {"resnet50": 5, "resnet18": 5, "mobilenet_v3": 6}


def _group_norm(channels: int) -> nn.GroupNorm:
    groups = max(g for g in range(1, 33) if channels % g == 0)
    return nn.GroupNorm(groups, channels)


def _norm_layer(norm: str):
    from torchvision.ops import misc as misc_nn_ops
    if norm == "batch":
        return nn.BatchNorm2d
    if norm == "frozen":
        return misc_nn_ops.FrozenBatchNorm2d
    if norm == "group":
        return _group_norm
    raise ValueError(f"norm must be one of {NORMS}, got {norm!r}")


def _stem_conv(trunk: nn.Module, name: str) -> tuple[nn.Module, str]:
    """The module holding the first convolution and that convolution's attribute name."""
    if name.startswith("resnet"):
        return trunk, "conv1"
    return trunk.features[0], "0"  # MobileNetV3: features[0] = Conv2dNormActivation


def _replace_stem(trunk: nn.Module, name: str, in_channels: int) -> None:
    parent, attr = _stem_conv(trunk, name)
    old: nn.Conv2d = getattr(parent, attr)
    if old.in_channels == in_channels:
        return
    new = nn.Conv2d(in_channels, old.out_channels, kernel_size=old.kernel_size,
                    stride=old.stride, padding=old.padding, bias=old.bias is not None)
    nn.init.kaiming_normal_(new.weight, mode="fan_out", nonlinearity="relu")
    setattr(parent, attr, new)


def adapt_stem_weight(weight: Tensor, in_channels: int) -> Tensor:
    """Map a 3-channel (RGB) first-conv weight ``O x 3 x k x k`` to ``in_channels`` inputs.

    1 (mosaic): the sum over R, G, B, so a grey input gives the same response.
    4 (packed R, G1, G2, B): R, G/2, G/2, B, so each colour keeps its weight.

    >>> w = torch.ones(2, 3, 1, 1)
    >>> adapt_stem_weight(w, 1)[:, :, 0, 0].tolist(), adapt_stem_weight(w, 4)[0, :, 0, 0].tolist()
    ([[3.0], [3.0]], [1.0, 0.5, 0.5, 1.0])
    """
    if weight.shape[1] != 3:
        raise ValueError(f"expected a 3-channel weight, got {tuple(weight.shape)}")
    if in_channels == 1:
        return weight.sum(dim=1, keepdim=True)
    if in_channels == 4:
        r, g, b = weight[:, 0:1], weight[:, 1:2], weight[:, 2:3]
        return torch.cat([r, g / 2, g / 2, b], dim=1)
    if in_channels == 3:
        return weight
    raise ValueError(f"cannot adapt a 3-channel stem to {in_channels} channels")


def load_trunk_weights(trunk: nn.Module, name: str, path: str | Path) -> None:
    """Load a local state dict into the classification trunk (before the FPN is added).

    Accepts torchvision's classification files (``resnet50-*.pth``, ``mobilenet_v3_large-*.pth``:
    the ``fc``/``classifier`` head is dropped) and detection files whose keys start with
    ``backbone.body.``. A 3-channel first convolution is adapted to a raw stem with
    :func:`adapt_stem_weight`. Anything else that does not fit is an :class:`InputError`.
    """
    path = Path(path)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise InputError(f"{path}: backbone weights file not found") from None
    except Exception as exc:  # unpickling errors of all kinds
        raise InputError(f"{path}: not a readable PyTorch weights file ({exc})") from None
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    if not isinstance(state, dict) or not all(isinstance(v, Tensor) for v in state.values()):
        raise InputError(f"{path}: expected a state dict of tensors")
    for prefix in ("backbone.inner.body.", "backbone.body.", "module."):
        if any(k.startswith(prefix) for k in state):
            state = {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}
            break
    head = ("fc.",) if name.startswith("resnet") else ("classifier.",)
    state = {k: v for k, v in state.items()
             if not k.startswith(head) and not k.endswith("num_batches_tracked")}
    own = {k: v for k, v in trunk.state_dict().items()
           if not k.startswith(head) and not k.endswith("num_batches_tracked")}
    stem_key = "conv1.weight" if name.startswith("resnet") else "features.0.0.weight"
    if stem_key in state and stem_key in own and state[stem_key].shape != own[stem_key].shape:
        try:
            state[stem_key] = adapt_stem_weight(state[stem_key], own[stem_key].shape[1])
        except ValueError as exc:
            raise InputError(f"{path}: first convolution does not fit: {exc}") from None
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    wrong = sorted(k for k in set(own) & set(state) if own[k].shape != state[k].shape)
    if missing or unexpected or wrong:
        parts = []
        if missing:
            parts.append(f"{len(missing)} missing (e.g. {', '.join(missing[:3])})")
        if unexpected:
            parts.append(f"{len(unexpected)} unexpected (e.g. {', '.join(unexpected[:3])})")
        if wrong:
            parts.append(f"{len(wrong)} of the wrong shape (e.g. {wrong[0]}: file "
                         f"{tuple(state[wrong[0]].shape)}, model {tuple(own[wrong[0]].shape)})")
        raise InputError(f"{path}: weights do not fit a {name} backbone: " + "; ".join(parts))
    trunk.load_state_dict(state, strict=False)  # strict on everything but num_batches_tracked


def build_fpn_backbone(name: BackboneName = "resnet50", *, in_channels: int = 3,
                       norm: NormName = "group", trainable_layers: int | None = None,
                       weights_path: str | Path | None = None,
                       train_stem: bool = False, fpn_channels: int = 256) -> nn.Module:
    """The image branch: a torchvision ``BackboneWithFPN`` (256 channels on every level).

    Args:
        name: ``resnet50`` | ``resnet18`` | ``mobilenet_v3`` (MobileNetV3-Large).
        in_channels: channels the first convolution takes (3, 1 or 4).
        norm: ``group`` (GroupNorm, up to 32 groups: our choice for random init and small
            batches), ``batch`` (BatchNorm2d, torchvision's for random init) or ``frozen``
            (FrozenBatchNorm2d, torchvision's with pretrained weights).
        trainable_layers: torchvision's count of trainable stages from the top; ``None`` =
            all of them.
        weights_path: a local state dict for the trunk (:func:`load_trunk_weights`).
        train_stem: keep the first convolution trainable whatever ``trainable_layers``
            says (raw stems see a new input domain).
        fpn_channels: width of every FPN level (ResNets only; torchvision's is 256). The
            FPN's 3 x 3 output convolutions and the RPN head run at this width on every
            level, so on small CPU models they cost more than the ResNet-18 trunk itself.
    """
    import torchvision
    from torchvision.models.detection.backbone_utils import (
        _mobilenet_extractor,
        _resnet_fpn_extractor,
    )

    if name not in BACKBONES:
        raise ValueError(f"backbone must be one of {BACKBONES}, got {name!r}")
    norm_layer = _norm_layer(norm)
    if name == "resnet50":
        trunk = torchvision.models.resnet50(weights=None, norm_layer=norm_layer)
    elif name == "resnet18":
        trunk = torchvision.models.resnet18(weights=None, norm_layer=norm_layer)
    else:
        trunk = torchvision.models.mobilenet_v3_large(weights=None, norm_layer=norm_layer)
    _replace_stem(trunk, name, in_channels)
    if weights_path is not None:
        load_trunk_weights(trunk, name, weights_path)
    max_layers = MAX_TRAINABLE[name]
    layers = max_layers if trainable_layers is None else int(trainable_layers)
    if not 0 <= layers <= max_layers:
        raise ValueError(f"trainable_layers for {name} must be in [0, {max_layers}], got {layers}")
    if name.startswith("resnet"):
        fpn = _resnet_fpn_extractor(trunk, layers)
        if fpn_channels != fpn.out_channels:
            fpn = _resnet_fpn_of_width(trunk, fpn, fpn_channels)
    else:
        fpn = _mobilenet_extractor(trunk, True, layers)
    if train_stem:
        stem = ([fpn.body.conv1, fpn.body.bn1] if name.startswith("resnet")
                else [fpn.body["0"]])  # MobileNetV3's first Conv2dNormActivation
        for module in stem:
            for p in module.parameters():
                p.requires_grad_(True)
    return fpn


def _resnet_fpn_of_width(trunk: nn.Module, reference: nn.Module, width: int) -> nn.Module:
    """torchvision's ResNet ``BackboneWithFPN`` (layers 1-4 + max-pool level) ``width`` wide;
    ``reference`` (the 256-wide one from the same trunk) gives the return layers."""
    from torchvision.models.detection.backbone_utils import BackboneWithFPN
    from torchvision.ops.feature_pyramid_network import LastLevelMaxPool

    stage2 = trunk.inplanes // 8
    return BackboneWithFPN(trunk, dict(reference.body.return_layers),
                           [stage2 * 2 ** i for i in range(4)], int(width),
                           extra_blocks=LastLevelMaxPool())


class _ChannelGate(torch.autograd.Function):
    """``f * scale[:, :, None, None]`` with a lean backward: the gradient of ``scale`` is
    ``einsum("bchw,bchw->bc")`` (a batched dot product), not a full-size ``g * f``
    temporary summed afterwards as autograd's broadcasting ``mul`` does."""

    @staticmethod
    def forward(ctx, f: Tensor, scale: Tensor) -> Tensor:
        ctx.save_for_backward(f, scale)
        return f * scale[:, :, None, None]

    @staticmethod
    def backward(ctx, g: Tensor):
        f, scale = ctx.saved_tensors
        grad_f = g * scale[:, :, None, None] if ctx.needs_input_grad[0] else None
        grad_scale = torch.einsum("bchw,bchw->bc", g, f) if ctx.needs_input_grad[1] else None
        return grad_f, grad_scale


def channel_gate(f: Tensor, scale: Tensor, shift: Tensor | None = None) -> Tensor:
    """``f * scale + shift`` per image and channel, broadcast over height and width.

    ``f``: ``B x C x H x W``; ``scale``, ``shift``: ``B x C``. Without gradients (inference)
    ``f`` is gated in place, so no copy of the feature map is made.

    >>> f = torch.ones(2, 3, 4, 5)
    >>> channel_gate(f, torch.tensor([[1., 2., 3.], [0., 1., 2.]]))[:, :, 0, 0].tolist()
    [[1.0, 2.0, 3.0], [0.0, 1.0, 2.0]]
    """
    if not torch.is_grad_enabled():
        f = f.mul_(scale[:, :, None, None])
        return f if shift is None else f.add_(shift[:, :, None, None])
    out = _ChannelGate.apply(f, scale)
    return out if shift is None else out + shift[:, :, None, None]


class ConditionedBackbone(nn.Module):
    """An FPN backbone gated per image by the camera settings of its batch.

    Args:
        inner: a ``BackboneWithFPN`` (``out_channels`` on every level).
        encoder: a :class:`CameraEncoder` (``raw-cam``) or ``None`` (``rgb``, ``raw``: the
            features pass unchanged and no settings are needed).
        repeat_input: repeat a 1-channel input this many times before the stem (the "fake
            3-channel copy", only when asked for with ``stem="replicate"``).

    ``forward(x: B x C x H x W, cameras: B x 4 | None) -> OrderedDict[str, B x 256 x h x w]``;
    with an encoder ``cameras`` (physical settings, one row per image) is required, without
    one it is ignored.
    """

    def __init__(self, inner: nn.Module, encoder: CameraEncoder | None = None,
                 repeat_input: int = 1) -> None:
        super().__init__()
        self.inner = inner
        self.out_channels = inner.out_channels
        self.register_module("encoder", encoder)
        self.repeat_input = int(repeat_input)

    def forward(self, x: Tensor, cameras: Tensor | None = None) -> "OrderedDict[str, Tensor]":
        if self.repeat_input > 1:
            x = x.expand(-1, self.repeat_input, -1, -1) if x.shape[1] == 1 else x
        feats = self.inner(x)
        if self.encoder is None:
            return feats
        if cameras is None:
            raise RuntimeError("this backbone is camera-conditioned: call the model as "
                               "model(images, cameras) so the settings reach it")
        if cameras.shape[0] != x.shape[0]:
            raise ValueError(f"{x.shape[0]} images but {cameras.shape[0]} camera settings")
        scale, shift = self.encoder(cameras.to(device=x.device))
        out: OrderedDict[str, Tensor] = OrderedDict()
        for k, f in feats.items():  # the features' dtype: bfloat16/float16 under autocast
            out[k] = channel_gate(f, scale.to(f.dtype),
                                  None if shift is None else shift.to(f.dtype))
        return out


def default_anchor_sizes(name: str) -> tuple[tuple[int, ...], ...]:
    """Anchors for images fed at their own size (no upscaling).

    torchvision's defaults (32..512 px) assume images resized to 800 px on the short side;
    a 400 x 600 frame fed as it is shows objects at half that scale, so the anchors are
    halved: 16, 32, 64, 128, 256 px (one size per level; MobileNet's 3 levels carry all five).

    >>> default_anchor_sizes("resnet18")
    ((16,), (32,), (64,), (128,), (256,))
    """
    sizes = (16, 32, 64, 128, 256)
    levels = FPN_LEVELS[name]
    if levels == len(sizes):
        return tuple((s,) for s in sizes)
    return (sizes,) * levels


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())

