"""Weight averaging: an exponential moving average (EMA) of the model (issue 21, lever 4).

After every optimiser step the average moves towards the model's weights::

    decay_n = decay * (1 - exp(-n / warmup_steps))      # n: updates so far, from 1
    ema     = decay_n * ema + (1 - decay_n) * weights

The warm-up keeps the first updates from averaging in the random initialisation (the
form of YOLOv5's ModelEMA; ``warmup_steps = 0`` gives the plain ``decay`` from the start).
Floating-point parameters and buffers are averaged, integer buffers (e.g. counters) copied.

In a run (``--ema-decay D``) it is one trainer hook, :class:`EmaHook`
(:func:`detector.engine.train.standard_hooks` places it after the validation and before
the checkpoints): it updates the average after each step (``after_step``); after each
validated epoch it evaluates the average on the same validation data (``metrics.csv``
columns ``val_ema_map_50``, ``val_ema_map_75``, ``val_ema_map``; their time is part of
``val_seconds``) and saves ``ema.pt`` (the average after the last finished epoch) and
``best-ema.pt`` (the average at its best validation ``best_metric``), weights-only
checkpoints that ``detector evaluate`` / ``predict`` read as they read ``best.pt``. Its
state goes into ``last.pt`` (key ``ema``, :meth:`EmaHook.state_dict`), so ``--resume``
continues the same average.
"""

from __future__ import annotations

import contextlib
import math
import time
from pathlib import Path
from typing import Any, Iterator, Mapping

import torch

from ..errors import InputError
from .hooks import validation_due, validation_metrics
from .trainer import HookBase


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


class EmaHook(HookBase):
    """The weight average of one training run as a trainer hook (see the module doc):
    ``out`` gets ``ema.pt`` / ``best-ema.pt``; ``val_ds`` (or ``None``) is the validation
    data the average is evaluated on, on the epochs :class:`~.hooks.Validation` runs."""

    def __init__(self, out: Path, decay: float, warmup_steps: int, best_metric: str,
                 val_ds=None) -> None:
        self.out, self.val_ds = Path(out), val_ds
        self.decay, self.warmup_steps, self.best_metric = decay, warmup_steps, best_metric
        self.ema: ModelEma | None = None
        self.best: float | None = None
        self.saved: Mapping[str, Any] | None = None

    def load_state_dict(self, ckpt: dict[str, Any]) -> None:
        """Keep ``ckpt["ema"]`` for :meth:`before_train` (the model exists only then)."""
        saved = ckpt.get("ema")
        if saved is None and int(ckpt.get("iteration", 0)) > 0:
            raise InputError("--resume: the saved run has no weight average (ema) to continue")
        self.saved = saved

    def before_train(self, trainer) -> None:
        self.ema = ModelEma(trainer.model, self.decay, self.warmup_steps)
        if self.saved is not None:
            self.ema.load_state_dict(self.saved)
            self.best = self.saved.get("best")

    def after_step(self, trainer) -> None:
        self.ema.update(trainer.model)

    def after_epoch(self, trainer) -> None:
        if self.val_ds is not None and validation_due(trainer):
            self.validate(trainer)
        if trainer.ctx.is_main:
            self.save(trainer)

    def validate(self, trainer) -> None:
        """``val_ema_*`` of the averaged weights in the epoch's record (rank 0 evaluates,
        every rank gets the record); its seconds are added to ``val_seconds``."""
        from .distributed import broadcast

        t_val = time.time()
        record = dict(trainer.record)
        with self.ema.swapped_in(trainer.model) as model:
            m = validation_metrics(model, self.val_ds, trainer)
        if m is not None:  # rank 0
            record.update({f"val_ema_{k}": v for k, v in m.items()})
            seconds = time.time() - t_val
            record["val_seconds"] = round(float(record.get("val_seconds") or 0.0) + seconds, 3)
        trainer.record.update(broadcast(record, trainer.ctx))

    def save(self, trainer) -> None:
        """Write ``ema.pt``, and ``best-ema.pt`` when this epoch's average is the best yet."""
        from ..checkpoint import save_checkpoint

        value = trainer.record.get(f"val_ema_{self.best_metric}")
        improved = value is not None and (self.best is None or value > self.best)
        if improved:
            self.best = float(value)
        state = dict(train_config=trainer.train_config, **trainer.checkpoint_state())
        with self.ema.swapped_in(trainer.model) as model:
            save_checkpoint(self.out / "ema.pt", model, **state)
            if improved:
                save_checkpoint(self.out / "best-ema.pt", model, **state)

    def state_dict(self) -> dict[str, Any]:
        """``{"ema": ...}``: what ``last.pt`` carries for ``--resume``."""
        return {"ema": {**self.ema.state_dict(), "best": self.best}}


__all__ = ["ModelEma", "EmaHook"]
