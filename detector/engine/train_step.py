"""One optimiser step of :func:`detector.engine.train.train`, with optional mixed precision.

``amp`` (``--amp``): the forward runs under ``torch.autocast`` — bfloat16 on the CPU,
float16 on CUDA with a ``GradScaler`` (float16's range needs the loss scaled up before
backward and the gradients unscaled before clipping and the step; bfloat16 has float32's
range and needs none). On CUDA the model is also put in ``channels_last`` memory format,
which lets cuDNN's tensor-core convolutions run without layout transposes. Losses, the
camera branch's statistics, the optimiser and the weights stay float32.
"""

from __future__ import annotations

from typing import Any

import torch


def cpu_has_native_bf16() -> bool | None:
    """Whether the CPU computes bfloat16 natively (AVX512-BF16 or AMX; Linux's
    ``/proc/cpuinfo``), ``None`` when unknown. Without it oneDNN emulates bfloat16 and
    ``--amp`` on the CPU is much slower than float32 (16x on a 2-core AMD EPYC, AVX2 only:
    ``benchmarks/bench_model.py --only amp``)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            flags = f.read()
    except OSError:
        return None
    return any(flag in flags for flag in ("avx512_bf16", "amx_bf16"))


def autocast_dtype(device) -> torch.dtype:
    """bfloat16 on the CPU, float16 on CUDA."""
    return torch.float16 if device.type == "cuda" else torch.bfloat16


def prepare_model(model, device, amp: bool):
    """``model`` on ``device``; ``channels_last`` for AMP on CUDA."""
    model.to(device)
    if amp and device.type == "cuda":
        model.to(memory_format=torch.channels_last)
    return model


class Stepper:
    """Forward (``net``: the model or its DDP wrapper), weighted backward, clip, step.

    ``forward(images, cameras, targets) -> losses``; ``backward(loss)``; then
    :meth:`step` (gradients are unscaled before ``step``, so they can be read in between).
    """

    def __init__(self, net, optimizer, scheduler, params, *, device, amp: bool,
                 grad_clip: float | None) -> None:
        self.net, self.optimizer, self.scheduler = net, optimizer, scheduler
        self.params, self.device, self.amp = params, device, bool(amp)
        self.grad_clip = grad_clip
        self.scaler = torch.amp.GradScaler(device.type, enabled=self.amp and device.type == "cuda")

    def forward(self, images, cameras, targets) -> dict[str, torch.Tensor]:
        with torch.autocast(self.device.type, dtype=autocast_dtype(self.device),
                            enabled=self.amp):
            losses = self.net(images, cameras, targets)
        return {k: v.float() for k, v in losses.items()}

    def backward(self, loss: torch.Tensor) -> None:
        self.optimizer.zero_grad(set_to_none=True)
        self.scaler.scale(loss).backward()
        if self.scaler.is_enabled():
            self.scaler.unscale_(self.optimizer)

    def step(self) -> None:
        if self.grad_clip:
            torch.nn.utils.clip_grad_norm_(self.params, self.grad_clip)
        self.scaler.step(self.optimizer)
        self.scaler.update()
        self.scheduler.step()

    def state_dict(self) -> dict[str, Any]:
        return {"scaler": self.scaler.state_dict()} if self.scaler.is_enabled() else {}

    def load_state_dict(self, ckpt: dict[str, Any]) -> None:
        if self.scaler.is_enabled() and ckpt.get("scaler"):
            self.scaler.load_state_dict(ckpt["scaler"])


__all__ = ["Stepper", "autocast_dtype", "prepare_model", "cpu_has_native_bf16"]
