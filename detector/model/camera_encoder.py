"""The camera branch of the paper's model: four camera settings -> a per-channel gate.

Shapes: ``cameras`` is ``B x 4`` in PHYSICAL units, order :data:`rawsight_format.rawmeta.CAMERA_KEYS`
(``iso``, ``exposure_time_s`` in seconds, ``f_number``, ``focal_length_mm``). The encoder
normalises them itself (log space, then the training split's :class:`CameraStats`, held as
buffers so a checkpoint is self-contained) and returns ``scale`` ``B x C`` and ``shift``
``B x C`` (``None`` for the multiplicative gate), ``C = 256`` (the FPN width).

The exact form (the paper leaves the attention's form and the gate's initialisation open)::

    c = (log(cameras) - mean) / std                        # B x 4, see detector.data.camera
    h = FC2(ReLU(FC1(c)))                                  # the paper's two FC layers, 4->256->256
    a = SelfAttention(h)       if attention else h         # re-weighting, B x 256
    multiply (paper):  scale = 1 + alpha * a,  shift = None              alpha: 256, init 0
    film:              scale = 1 + W_s a + b_s,  shift = W_b a + b_b     W, b: init 0

``SelfAttention`` reads the 256 features as ``T = 16`` tokens of 16 features and applies one
pre-norm multi-head self-attention block with a residual, then a LayerNorm over all 256
features::

    X = h.view(B, T, 256 // T)
    Y = X + MultiheadAttention(LN(X), LN(X), LN(X))        # 4 heads
    a = LN_out(Y.view(B, 256))

The closing LayerNorm fixes the scale of the re-weighted features, which is what the authors
needed attention for (without it "some features collapse to zero and others explode").
The gate starts at exactly 1 (``alpha = 0``; the FiLM head's weights and bias are 0), so at
initialisation ``raw-cam`` computes exactly what ``raw`` computes; gradients reach ``alpha``
(or the FiLM head) from the first step and the rest of the branch from the second.
"""

from __future__ import annotations

from typing import Literal

import torch
from torch import Tensor, nn

GateForm = Literal["multiply", "film"]
GATE_FORMS = ("multiply", "film")


class FeatureSelfAttention(nn.Module):
    """Self-attention over one feature vector read as ``tokens`` tokens.

    ``forward(h: B x C) -> B x C``.

    >>> attn = FeatureSelfAttention(32, tokens=4, heads=2)
    >>> tuple(attn(torch.zeros(3, 32) + 1.0).shape)
    (3, 32)
    """

    def __init__(self, channels: int = 256, tokens: int = 16, heads: int = 4) -> None:
        super().__init__()
        if channels % tokens:
            raise ValueError(f"channels ({channels}) must be divisible by tokens ({tokens})")
        dim = channels // tokens
        if dim % heads:
            raise ValueError(f"token width ({dim}) must be divisible by heads ({heads})")
        self.tokens = tokens
        self.norm_in = nn.LayerNorm(dim)
        self.attn = nn.MultiheadAttention(dim, heads, batch_first=True)
        self.norm_out = nn.LayerNorm(channels)

    def forward(self, h: Tensor) -> Tensor:
        b, c = h.shape
        x = h.reshape(b, self.tokens, c // self.tokens)
        q = self.norm_in(x)
        y = x + self.attn(q, q, q, need_weights=False)[0]
        return self.norm_out(y.reshape(b, c))


class CameraEncoder(nn.Module):
    """Physical camera settings ``B x 4`` -> ``(scale B x C, shift B x C or None)``.

    Args:
        channels: width of the gate (the FPN's ``out_channels``, 256).
        hidden: width of the first FC layer.
        attention: use :class:`FeatureSelfAttention` (the paper's) or skip it (ablation).
        gate: ``"multiply"`` (the paper's element-wise product) or ``"film"`` (scale and shift).
        camera_mean, camera_std: the log-space standardisation of
            :class:`detector.data.camera.CameraStats` (kept as buffers).

    >>> enc = CameraEncoder(channels=32, hidden=32, tokens=4, heads=2)
    >>> scale, shift = enc(torch.tensor([[100.0, 0.01, 4.0, 35.0], [3200.0, 0.5, 16.0, 8.0]]))
    >>> tuple(scale.shape), shift is None, bool((scale == 1).all())
    ((2, 32), True, True)
    """

    def __init__(self, channels: int = 256, *, hidden: int = 256, attention: bool = True,
                 gate: GateForm = "multiply", tokens: int = 16, heads: int = 4,
                 camera_mean: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0),
                 camera_std: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)) -> None:
        super().__init__()
        if gate not in GATE_FORMS:
            raise ValueError(f"gate must be one of {GATE_FORMS}, got {gate!r}")
        if len(camera_mean) != 4 or len(camera_std) != 4 or min(camera_std) <= 0:
            raise ValueError("camera_mean and camera_std need 4 values each, stds positive")
        self.channels = channels
        self.gate = gate
        self.register_buffer("camera_mean", torch.tensor(camera_mean, dtype=torch.float32))
        self.register_buffer("camera_std", torch.tensor(camera_std, dtype=torch.float32))
        self.fc1 = nn.Linear(4, hidden)
        self.fc2 = nn.Linear(hidden, channels)
        self.attention = FeatureSelfAttention(channels, tokens, heads) if attention else None
        if gate == "multiply":
            self.alpha = nn.Parameter(torch.zeros(channels))
            self.film = None
        else:
            self.alpha = None
            self.film = nn.Linear(channels, 2 * channels)
            nn.init.zeros_(self.film.weight)
            nn.init.zeros_(self.film.bias)

    def normalise(self, cameras: Tensor) -> Tensor:
        """Physical ``B x 4`` -> standardised log features ``B x 4`` (same as CameraStats)."""
        if cameras.ndim != 2 or cameras.shape[1] != 4:
            raise ValueError(f"cameras must be B x 4 (iso, exposure_time_s, f_number, "
                             f"focal_length_mm), got shape {tuple(cameras.shape)}")
        cameras = cameras.to(dtype=torch.float32)
        if not bool(torch.isfinite(cameras).all()) or not bool((cameras > 0).all()):
            raise ValueError("camera settings must be positive and finite, got "
                             f"{cameras.detach().cpu().tolist()}")
        logs = torch.stack([torch.log2(cameras[:, 0]), torch.log2(cameras[:, 1]),
                            torch.log2(cameras[:, 2]), torch.log(cameras[:, 3])], dim=1)
        return (logs - self.camera_mean) / self.camera_std

    def forward(self, cameras: Tensor) -> tuple[Tensor, Tensor | None]:
        c = self.normalise(cameras)
        h = self.fc2(torch.relu(self.fc1(c)))
        a = self.attention(h) if self.attention is not None else h
        if self.film is None:
            return 1.0 + self.alpha * a, None
        d = self.film(a)
        return 1.0 + d[:, : self.channels], d[:, self.channels:]
