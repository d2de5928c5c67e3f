"""The camera branch's training: its parameter groups and the statistics logged per step.

The branch (:class:`detector.model.camera_encoder.CameraEncoder`) starts as the identity
(its gate ``alpha`` or FiLM head is zero), so ``raw-cam`` starts equal to ``raw``; its
gradients are then proportional to that small gate. It gets ``camera_lr_factor`` times the
base lr, and no weight decay on the gate, which would pull it back to the identity.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .config import TrainConfig


def param_groups(model, cfg: "TrainConfig") -> list[dict]:
    """SGD parameter groups: the image branch at the base lr and weight decay; the camera
    branch (raw-cam) at ``camera_lr_factor`` x lr, its gate without weight decay."""
    encoder = model.frcnn.backbone.encoder if model.uses_camera else None
    branch = {id(p) for p in encoder.parameters()} if encoder is not None else set()
    gate = set()
    if encoder is not None:
        gate = {id(p) for p in ([encoder.alpha] if encoder.alpha is not None
                                else list(encoder.film.parameters()))}
    trainable = [p for p in model.parameters() if p.requires_grad]
    groups = [{"name": "image", "params": [p for p in trainable if id(p) not in branch],
               "lr": cfg.lr, "weight_decay": cfg.weight_decay}]
    if encoder is not None:
        lr = cfg.lr * cfg.camera_lr_factor
        groups.append({"name": "camera", "lr": lr, "weight_decay": cfg.weight_decay,
                       "params": [p for p in trainable if id(p) in branch and id(p) not in gate]})
        groups.append({"name": "camera_gate", "lr": lr, "weight_decay": 0.0,
                       "params": [p for p in trainable if id(p) in gate]})
    return [g for g in groups if g["params"]]


def camera_branch_stats(model, cameras) -> dict[str, float]:
    """Gradient norm of the camera branch (call after ``backward``) and its gate's spread
    on this batch: ``gate_min``/``gate_mean``/``gate_max`` over images and channels of the
    multiplicative scale (1 everywhere at initialisation). Empty for models without one."""
    import torch

    if not model.uses_camera:
        return {}
    encoder = model.frcnn.backbone.encoder
    grads = [p.grad.detach().flatten() for p in encoder.parameters() if p.grad is not None]
    norm = float(torch.cat(grads).norm()) if grads else 0.0
    with torch.no_grad():
        scale, _ = encoder(cameras)
    return {"camera_grad_norm": norm, "gate_min": float(scale.min()),
            "gate_mean": float(scale.mean()), "gate_max": float(scale.max())}


__all__ = ["param_groups", "camera_branch_stats"]
