"""Weight averaging: an exponential moving average (EMA) of the model (issue 21, lever 4).

After every optimiser step the average moves towards the model's weights::

    decay_n = decay * (1 - exp(-n / warmup_steps))      # n: updates so far, from 1
    ema     = decay_n * ema + (1 - decay_n) * weights

The warm-up keeps the first updates from averaging in the random initialisation (the
form of YOLOv5's ModelEMA; ``warmup_steps = 0`` gives the plain ``decay`` from the start).
Floating-point parameters and buffers are averaged, integer buffers (e.g. counters) copied.

In a run (``--ema-decay D``, :func:`detector.engine.train.train`): :class:`EmaTracker`
updates the average after each step, evaluates it beside the raw weights at every
validation (``metrics.csv`` columns ``val_ema_map_50``, ``val_ema_map_75``, ``val_ema_map``),
and saves ``ema.pt`` (the average after the last finished epoch) and ``best-ema.pt`` (the
average at its best validation ``best_metric``), weights-only checkpoints that ``detector
evaluate`` / ``predict`` read as they read ``best.pt``. Its state goes into ``last.pt``
(key ``ema``), so ``--resume`` continues the same average.
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Any, Iterator, Mapping

import torch

from ..errors import InputError

#: metrics.csv columns of the averaged model.
EMA_METRIC_COLUMNS = ("val_ema_map_50", "val_ema_map_75", "val_ema_map")


class ModelEma:
    """The moving average of a model's ``state_dict`` (see the module doc).

    >>> m = torch.nn.Linear(1, 1, bias=False)
    >>> _ = m.weight.data.fill_(0.0)
    >>> ema = ModelEma(m, decay=0.5, warmup_steps=0)
    >>> _ = m.weight.data.fill_(1.0); ema.update(m)
    >>> float(ema.shadow["weight"])
    0.5
    """

    def __init__(self, model: torch.nn.Module, decay: float, warmup_steps: int = 0) -> None:
        if not (math.isfinite(decay) and 0.0 < decay < 1.0):
            raise InputError(f"--ema-decay must be in (0, 1), got {decay}")
        if warmup_steps < 0:
            raise InputError(f"--ema-warmup-steps must be >= 0, got {warmup_steps}")
        self.decay, self.warmup_steps = float(decay), int(warmup_steps)
        self.updates = 0
        self.shadow = {k: v.detach().clone() for k, v in model.state_dict().items()}

    def decay_at(self, updates: int) -> float:
        """The decay of update number ``updates`` (1-based)."""
        if self.warmup_steps == 0:
            return self.decay
        return self.decay * (1.0 - math.exp(-updates / self.warmup_steps))

    @torch.no_grad()
    def update(self, model: torch.nn.Module) -> None:
        """Move the average towards ``model``'s current weights (after an optimiser step)."""
        self.updates += 1
        d = self.decay_at(self.updates)
        for k, v in model.state_dict().items():
            s = self.shadow[k]
            if s.dtype.is_floating_point:
                s.mul_(d).add_(v.detach().to(s.dtype), alpha=1.0 - d)
            else:
                s.copy_(v)

    def state_dict(self) -> dict[str, Any]:
        return {"decay": self.decay, "warmup_steps": self.warmup_steps,
                "updates": self.updates,
                "shadow": {k: v.detach().cpu().clone() for k, v in self.shadow.items()}}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        shadow = state.get("shadow") or {}
        if set(shadow) != set(self.shadow):
            raise InputError("the saved weight average does not match this model's weights")
        self.updates = int(state["updates"])
        for k, v in shadow.items():
            self.shadow[k].copy_(v)

    @contextlib.contextmanager
    def swapped_in(self, model: torch.nn.Module) -> Iterator[torch.nn.Module]:
        """``model`` holding the averaged weights inside the block, its own ones after."""
        backup = {k: v.detach().clone() for k, v in model.state_dict().items()}
        model.load_state_dict(self.shadow)
        try:
            yield model
        finally:
            model.load_state_dict(backup)


class EmaTracker:
    """The weight average of one training run: update, validate, save (module doc)."""

    def __init__(self, model: torch.nn.Module, decay: float, warmup_steps: int,
                 best_metric: str, saved: Mapping[str, Any] | None = None) -> None:
        self.ema = ModelEma(model, decay, warmup_steps)
        self.best_metric = best_metric
        self.best: float | None = None
        if saved is not None:
            self.ema.load_state_dict(saved)
            self.best = saved.get("best")

    @classmethod
    def for_run(cls, cfg, model, ckpt: Mapping[str, Any] | None) -> "EmaTracker | None":
        """The tracker of a run with ``cfg.ema_decay`` set (``None`` without), resumed from
        ``ckpt["ema"]`` when continuing a run."""
        if cfg.ema_decay is None:
            return None
        saved = ckpt.get("ema") if ckpt is not None else None
        if ckpt is not None and saved is None and int(ckpt.get("iteration", 0)) > 0:
            raise InputError("--resume: the saved run has no weight average (ema) to continue")
        return cls(model, cfg.ema_decay, cfg.ema_warmup_steps, cfg.best_metric, saved)

    def after_step(self, model: torch.nn.Module) -> None:
        self.ema.update(model)

    def validate(self, model, evaluate) -> dict[str, Any]:
        """``evaluate(model) -> {"map_50": ..} | None`` run on the averaged weights, as
        ``val_ema_*`` record entries (empty where ``evaluate`` gives None: other ranks)."""
        with self.ema.swapped_in(model):
            m = evaluate(model)
        if m is None:
            return {}
        return {f"val_ema_{k}": v for k, v in m.items()}

    def checkpoint_extra(self) -> dict[str, Any]:
        """What ``last.pt`` carries for ``--resume``."""
        return {"ema": {**self.ema.state_dict(), "best": self.best}}

    def save(self, out: Path, model, record: Mapping[str, Any], save_checkpoint,
             **ckpt_state) -> None:
        """Write ``ema.pt``, and ``best-ema.pt`` when this epoch's average is the best yet."""
        value = record.get(f"val_ema_{self.best_metric}")
        improved = value is not None and (self.best is None or value > self.best)
        if improved:
            self.best = float(value)
        with self.ema.swapped_in(model):
            save_checkpoint(Path(out) / "ema.pt", model, **ckpt_state)
            if improved:
                save_checkpoint(Path(out) / "best-ema.pt", model, **ckpt_state)


__all__ = ["ModelEma", "EmaTracker", "EMA_METRIC_COLUMNS"]
