"""The training loop and its hooks, after detectron2's engine (``TrainerBase`` + ``HookBase``).

:class:`TrainerBase` owns the loop over epochs and steps and the state every hook may read
or change: ``model``, ``optimizer``, ``scheduler``, ``epoch`` (0-based), ``iteration``
(optimiser steps done), ``step`` (index in the epoch), the step's reduced losses
(``step_loss``, ``step_values``), the epoch's ``record`` and the run's ``history`` and
``best``. A subclass says what one step is (:meth:`TrainerBase.run_step`) and which
batches an epoch has (:meth:`TrainerBase.epoch_batches`).

Everything else is a hook (:class:`HookBase`), called in the order given:

- ``before_train`` / ``after_train`` (``after_train`` also when the run fails);
- ``before_epoch``; ``after_epoch``: the epoch's ``record`` (losses and step metrics
  averaged, already in ``history``) is filled in by the hooks in turn (validation,
  seconds), then checkpointed and logged;
- per step: ``before_step``, ``after_forward`` (losses known, before backward),
  ``after_backward`` (gradients present, before the optimiser step), ``after_step``;
- ``state_dict()`` / ``load_state_dict(ckpt)``: what a hook adds to ``last.pt`` and reads
  back on resume (e.g. averaged weights).

A hook stops the run after the current epoch with ``trainer.stop = True``.
"""

from __future__ import annotations

from typing import Any, Iterable

#: torchvision Faster R-CNN's losses, averaged per epoch into the record.
LOSS_KEYS = ("loss_classifier", "loss_box_reg", "loss_objectness", "loss_rpn_box_reg")


class HookBase:
    """A training hook: override the calls it needs (each gets the trainer)."""

    def before_train(self, trainer: "TrainerBase") -> None:
        pass

    def after_train(self, trainer: "TrainerBase") -> None:
        pass

    def before_epoch(self, trainer: "TrainerBase") -> None:
        pass

    def after_epoch(self, trainer: "TrainerBase") -> None:
        pass

    def before_step(self, trainer: "TrainerBase") -> None:
        pass

    def after_forward(self, trainer: "TrainerBase") -> None:
        pass

    def after_backward(self, trainer: "TrainerBase") -> None:
        pass

    def after_step(self, trainer: "TrainerBase") -> None:
        pass

    def state_dict(self) -> dict[str, Any]:
        """Entries this hook adds to the resumable checkpoint (``last.pt``); keys must not
        clash with the checkpoint's own or another hook's."""
        return {}

    def load_state_dict(self, ckpt: dict[str, Any]) -> None:
        """Take this hook's entries back from a checkpoint being resumed."""


class TrainerBase:
    """The epoch/step loop (see the module doc). ``hooks`` run in list order."""

    loss_keys: tuple[str, ...] = LOSS_KEYS

    def __init__(self, model, optimizer, scheduler, hooks: Iterable[HookBase]) -> None:
        self.model, self.optimizer, self.scheduler = model, optimizer, scheduler
        self.hooks: list[HookBase] = list(hooks)
        self.epoch = 0
        self.start_epoch = 0
        self.iteration = 0
        self.step = 0
        self.history: list[dict[str, Any]] = []
        self.best: dict[str, Any] | None = None
        self.record: dict[str, Any] = {}
        self.step_loss = 0.0
        self.step_values: dict[str, float] = {}
        #: per-step statistics by group (``{"camera": {"gate_mean": ...}}``), set by hooks in
        #: ``after_backward``; averaged per epoch into the record, logged per step.
        self.step_metrics: dict[str, dict[str, float]] = {}
        self.stop = False

    # -- what a subclass provides ---------------------------------------------------------
    def epoch_batches(self, epoch: int) -> Iterable:
        """The batches of epoch ``epoch``, in order."""
        raise NotImplementedError

    def run_step(self, batch) -> None:
        """One optimiser step on ``batch``: set ``step_loss`` / ``step_values``, call the
        ``after_forward`` and ``after_backward`` hooks around backward, count
        ``iteration``."""
        raise NotImplementedError

    # -- the loop -------------------------------------------------------------------------
    def call(self, name: str) -> None:
        """Call hook method ``name`` of every hook, in order."""
        for hook in self.hooks:
            getattr(hook, name)(self)

    def train(self, start_epoch: int, max_epochs: int) -> None:
        """Epochs ``start_epoch .. max_epochs - 1`` (fewer when a hook sets ``stop``)."""
        self.start_epoch = start_epoch
        try:
            self.call("before_train")
            for epoch in range(start_epoch, max_epochs):
                self.epoch = epoch
                self.call("before_epoch")
                self.run_epoch(epoch)
                self.call("after_epoch")
                if self.stop:
                    break
        finally:
            self.call("after_train")

    def run_epoch(self, epoch: int) -> None:
        """The epoch's steps, then its ``record`` (means of the losses and step metrics)
        appended to ``history``."""
        loss_sums = {k: 0.0 for k in self.loss_keys}
        loss_sums["loss"] = 0.0
        metric_sums: dict[str, float] = {}
        steps = 0
        for step, batch in enumerate(self.epoch_batches(epoch)):
            self.step, self.step_metrics = step, {}
            self.call("before_step")
            self.run_step(batch)
            steps += 1
            for k in self.loss_keys:
                loss_sums[k] += self.step_values.get(k, 0.0)
            for group in self.step_metrics.values():
                for k, v in group.items():
                    metric_sums[k] = metric_sums.get(k, 0.0) + v
            loss_sums["loss"] += self.step_loss
            self.call("after_step")
        self.record = {"epoch": epoch + 1, "iterations": self.iteration,
                       "lr": self.optimizer.param_groups[0]["lr"]}
        self.record.update({k: loss_sums[k] / max(1, steps) for k in ("loss", *self.loss_keys)})
        self.record.update({k: v / max(1, steps) for k, v in metric_sums.items()})
        self.history.append(self.record)

    # -- checkpoints ----------------------------------------------------------------------
    def checkpoint_state(self) -> dict[str, Any]:
        """The run's progress for a checkpoint (``history``, ``best``, ``epoch`` done,
        ``iteration``)."""
        return dict(history=self.history, best=self.best, epoch=self.epoch + 1,
                    iteration=self.iteration)

    def hook_states(self) -> dict[str, Any]:
        """Every hook's :meth:`HookBase.state_dict`, merged."""
        out: dict[str, Any] = {}
        for hook in self.hooks:
            out.update(hook.state_dict())
        return out

    def load_progress(self, ckpt: dict[str, Any]) -> int:
        """Take ``history``, ``best``, ``iteration`` and the hooks' state from a resumed
        checkpoint; returns the epoch to continue from."""
        self.history, self.best = list(ckpt.get("history") or []), ckpt.get("best")
        self.iteration = int(ckpt["iteration"])
        for hook in self.hooks:
            hook.load_state_dict(ckpt)
        return int(ckpt["epoch"])


__all__ = ["HookBase", "TrainerBase", "LOSS_KEYS"]
