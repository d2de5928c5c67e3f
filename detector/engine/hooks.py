"""The hooks of ``detector train`` (:class:`detector.engine.trainer.HookBase`), in the order
:func:`detector.engine.train.train` runs them:

- :class:`CameraBranchStats`: the camera branch's gradient norm and gate spread per step;
- :class:`NonFiniteLossGuard`: stops the run at the first NaN/inf loss;
- :class:`Validation`: mAP on the validation data every ``val_every`` epochs;
- :class:`detector.engine.ema.EmaHook` (with ``ema_decay``): the weight average, updated
  after every step, validated beside the weights, saved as ``ema.pt`` / ``best-ema.pt``;
- :class:`EpochTimer`: the epoch's seconds (validation included);
- :class:`BestCheckpoint`: ``best.pt``, the best epoch so far;
- :class:`Checkpoint`: ``last.pt`` after every epoch (what ``--resume`` continues);
- :class:`Logging`: ``metrics.csv``, TensorBoard and the progress bar and lines;
- :class:`Callbacks`: the public :class:`Hooks` (``on_step``, ``on_epoch_end``).

Hooks read the trainer's state (:class:`detector.engine.train.DetectorTrainer`: ``cfg``,
``ctx``, ``device``, the step's batch) and write only their own part of it.
"""

from __future__ import annotations

import csv
import io
import math
import sys
import time
from pathlib import Path
from typing import Any, Mapping

from rawsight_format.atomic import atomic_write_text

from ..errors import InputError
from .config import METRIC_KEYS
from .trainer import LOSS_KEYS, HookBase

#: Per-epoch means of the camera branch's training statistics (raw-cam; see camera_branch_stats).
CAMERA_KEYS_LOGGED = ("camera_grad_norm", "gate_min", "gate_mean", "gate_max")
METRICS_COLUMNS = ("epoch", "iterations", "lr", "loss", *LOSS_KEYS,
                   *(f"val_{k}" for k in METRIC_KEYS), *CAMERA_KEYS_LOGGED, "seconds",
                   "val_seconds")
#: metrics.csv columns of the weight average (:mod:`detector.engine.ema`), after the
#: ``val_*`` ones, present only in runs that keep one.
EMA_METRIC_COLUMNS = tuple(f"val_ema_{k}" for k in METRIC_KEYS)


class NonFiniteLossError(InputError):
    """Training stopped: a loss became NaN or infinite (the message says where)."""


class Hooks:
    """Callbacks for tests and tools: ``on_step(epoch, step, losses)`` after every step,
    ``on_epoch_end(epoch, record)`` after an epoch's checkpoint is written (a true return
    value stops the run there, e.g. once a target mAP is reached)."""

    def on_step(self, epoch: int, step: int, losses: Mapping[str, float]) -> None:
        pass

    def on_epoch_end(self, epoch: int, record: Mapping[str, Any]) -> bool | None:
        return None


class Callbacks(HookBase):
    """The public :class:`Hooks` as a trainer hook."""

    def __init__(self, hooks: Hooks) -> None:
        self.hooks = hooks

    def after_step(self, trainer) -> None:
        self.hooks.on_step(trainer.epoch, trainer.step, trainer.step_values)

    def after_epoch(self, trainer) -> None:
        if self.hooks.on_epoch_end(trainer.epoch, trainer.record):
            trainer.stop = True


class CameraBranchStats(HookBase):
    """raw-cam: the camera branch's gradient norm and gate spread of every step
    (:func:`detector.engine.camera_branch.camera_branch_stats`), as step metrics
    ``camera/...`` (averaged into the epoch's record)."""

    def after_backward(self, trainer) -> None:
        from .camera_branch import camera_branch_stats

        branch = camera_branch_stats(trainer.model, trainer.batch_cameras)
        if branch:
            trainer.step_metrics["camera"] = branch


class NonFiniteLossGuard(HookBase):
    """Raises :class:`NonFiniteLossError` before backward when the step's loss is not finite
    (``last.pt`` keeps the last good epoch)."""

    def __init__(self, last_path: Path) -> None:
        self.last_path = last_path

    def after_forward(self, trainer) -> None:
        if math.isfinite(trainer.step_loss):
            return
        bad = ", ".join(f"{k}={v:g}" for k, v in trainer.step_values.items())
        ids = [int(t["image_id"]) for t in trainer.batch_targets]
        done = trainer.checkpointed_epoch
        kept = (f"the last good checkpoint is {self.last_path} (after epoch {done})"
                if done is not None else "no checkpoint was written yet")
        raise NonFiniteLossError(
            f"training stopped: non-finite loss ({bad}) at epoch {trainer.epoch + 1}, "
            f"step {trainer.step + 1} (image_ids {ids}); {kept}; try a lower --lr or "
            "check those images")


def validation_due(trainer) -> bool:
    """Whether the epoch just done is validated: every ``val_every``-th and the last."""
    done, cfg = trainer.epoch + 1, trainer.cfg
    return done % cfg.val_every == 0 or done == cfg.epochs


def validation_metrics(model, val_ds, trainer) -> dict[str, float] | None:
    """``{"map_50": .., "map_75": .., "map": ..}`` of ``model`` on ``val_ds`` (every rank
    infers its share; ``None`` on ranks other than 0)."""
    from .distributed import gathered_inference
    from .evaluate import evaluate_detections

    found = gathered_inference(model, val_ds, trainer.ctx, device=trainer.device,
                               batch_size=trainer.cfg.batch, workers=trainer.cfg.workers)
    if found is None:
        return None
    gts, dets, cams = found
    m = evaluate_detections(gts, dets, cameras=cams)
    return {k: m["overall"][k] for k in METRIC_KEYS}


class Validation(HookBase):
    """mAP of the model on ``val_ds`` after every ``val_every``-th epoch and the last
    (``val_map_50``, ... and ``val_seconds`` in the record; rank 0 evaluates)."""

    def __init__(self, val_ds) -> None:
        self.val_ds = val_ds

    def due(self, trainer) -> bool:
        return validation_due(trainer)

    def after_epoch(self, trainer) -> None:
        from .distributed import broadcast

        if not self.due(trainer):
            return
        t_val = time.time()
        record = dict(trainer.record)
        m = validation_metrics(trainer.model, self.val_ds, trainer)
        if m is not None:  # rank 0
            record.update({f"val_{k}": v for k, v in m.items()})
            record["val_seconds"] = round(time.time() - t_val, 3)
        trainer.record.update(broadcast(record, trainer.ctx))


class EpochTimer(HookBase):
    """``seconds`` of the epoch in its record (validation included: place it after)."""

    def before_epoch(self, trainer) -> None:
        self.t0 = time.time()

    def after_epoch(self, trainer) -> None:
        trainer.record["seconds"] = round(time.time() - self.t0, 3)


def better(record: dict, best: dict | None, metric: str, has_val: bool) -> bool:
    """Whether ``record`` beats ``best``: a higher ``val_<metric>`` with validation data,
    else a lower mean training loss.

    >>> better({"loss": 1.0}, {"loss": 2.0}, "map_50", False)
    True
    >>> better({"val_map_50": None}, None, "map_50", True)
    False
    """
    if has_val:
        v = record.get(f"val_{metric}")
        if v is None:
            return False
        b = None if best is None else best.get(f"val_{metric}")
        return b is None or v > b
    return best is None or record["loss"] < best["loss"]


class BestCheckpoint(HookBase):
    """``trainer.best`` and ``best.pt`` (weights only) whenever an epoch beats it."""

    def __init__(self, best_path: Path, has_val: bool) -> None:
        self.best_path, self.has_val = best_path, has_val

    def after_epoch(self, trainer) -> None:
        from ..checkpoint import save_checkpoint

        if not better(trainer.record, trainer.best, trainer.cfg.best_metric, self.has_val):
            return
        trainer.best = dict(trainer.record)
        if trainer.ctx.is_main:
            save_checkpoint(self.best_path, trainer.model, train_config=trainer.train_config,
                            **trainer.checkpoint_state())


class Checkpoint(HookBase):
    """``last.pt`` after every epoch: model, optimiser, scheduler, RNG states, the step's
    own state (gradient scaler) and every hook's :meth:`~HookBase.state_dict`; sets
    ``trainer.checkpointed_epoch`` once every rank is past it."""

    def __init__(self, last_path: Path) -> None:
        self.last_path = last_path

    def after_epoch(self, trainer) -> None:
        from ..checkpoint import rng_state, save_checkpoint
        from .distributed import barrier

        if trainer.ctx.is_main:
            save_checkpoint(self.last_path, trainer.model, optimizer=trainer.optimizer,
                            scheduler=trainer.scheduler, rng=rng_state(),
                            extra={**trainer.stepper.state_dict(), **trainer.hook_states()},
                            train_config=trainer.train_config, **trainer.checkpoint_state())
        barrier(trainer.ctx)
        trainer.checkpointed_epoch = trainer.epoch + 1


def metrics_columns(history: list[dict]) -> list[str]:
    """The columns of ``metrics.csv``: :data:`METRICS_COLUMNS`, with
    :data:`EMA_METRIC_COLUMNS` after the ``val_*`` ones when a record has them.

    >>> metrics_columns([{k: 0.5 for k in EMA_METRIC_COLUMNS}])[10:15]
    ['val_map', 'val_ema_map_50', 'val_ema_map_75', 'val_ema_map', 'camera_grad_norm']
    >>> metrics_columns([{"loss": 1.0}]) == list(METRICS_COLUMNS)
    True
    """
    ema = [k for k in EMA_METRIC_COLUMNS if any(k in rec for rec in history)]
    cut = METRICS_COLUMNS.index(f"val_{METRIC_KEYS[-1]}") + 1
    return [*METRICS_COLUMNS[:cut], *ema, *METRICS_COLUMNS[cut:]]


def write_metrics_csv(path: Path, history: list[dict]) -> None:
    """``metrics.csv``: one row per epoch record, :func:`metrics_columns` (empty: not
    measured)."""
    cols = metrics_columns(history)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for rec in history:
        w.writerow({k: ("" if rec.get(k) is None else rec.get(k)) for k in cols})
    atomic_write_text(path, buf.getvalue())


def tensorboard_writer(log_dir: Path, purge_step: int):
    """A TensorBoard ``SummaryWriter`` (``None`` without tensorboard: the run still trains)."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(log_dir=str(log_dir), purge_step=purge_step or None)


class Logging(HookBase):
    """Rank 0: ``metrics.csv`` and TensorBoard (``tb/``: per-step losses, lr and step
    metrics; per-epoch record) in ``out``; with ``progress`` a bar per epoch and a line
    after it."""

    def __init__(self, out: Path, progress: bool) -> None:
        self.out, self.progress = out, progress
        self.writer = self.bar = None

    def before_train(self, trainer) -> None:
        from .train_step import cpu_has_native_bf16

        if trainer.ctx.is_main:
            self.writer = tensorboard_writer(self.out / "tb", purge_step=trainer.iteration)
        if self.progress and trainer.cfg.amp and trainer.device.type == "cpu" \
                and cpu_has_native_bf16() is False:
            print("note: --amp on a CPU without native bfloat16 (AVX512-BF16 or AMX) is "
                  "emulated and much slower than float32 here", flush=True)

    def before_epoch(self, trainer) -> None:
        from rawsight_format.progress import progress_bar

        # not on a terminal: a plain line every 30 s within an epoch (the epoch line of
        # after_epoch is the per-epoch report)
        self.bar = progress_bar(total=trainer.steps_per_epoch, disable=not self.progress,
                                desc=f"epoch {trainer.epoch + 1}/{trainer.cfg.epochs}",
                                unit="step", leave=False, every_percent=None,
                                dynamic_ncols=True)

    def after_step(self, trainer) -> None:
        lr = trainer.optimizer.param_groups[0]["lr"]
        if self.writer is not None:
            it = trainer.iteration
            self.writer.add_scalar("train/loss", trainer.step_loss, it)
            for k, v in trainer.step_values.items():
                self.writer.add_scalar(f"train/{k}", v, it)
            self.writer.add_scalar("train/lr", lr, it)
            for group, values in trainer.step_metrics.items():
                for k, v in values.items():
                    self.writer.add_scalar(f"{group}/{k}", v, it)
        self.bar.set_postfix(loss=f"{trainer.step_loss:.3f}", lr=f"{lr:.2e}")
        self.bar.update(1)

    def after_epoch(self, trainer) -> None:
        from rawsight_format.progress import write_line

        self.bar.close()
        record = trainer.record
        if trainer.ctx.is_main:
            write_metrics_csv(self.out / "metrics.csv", trainer.history)
        if self.writer is not None:
            for k, v in record.items():
                if k not in ("epoch", "iterations") and v is not None:
                    self.writer.add_scalar(f"epoch/{k}", v, trainer.epoch + 1)
            self.writer.flush()
        if self.progress:
            val = "".join(f" val {k} {record[f'val_{k}']:.3f}" for k in METRIC_KEYS
                          if record.get(f"val_{k}") is not None)
            write_line(f"epoch {trainer.epoch + 1}/{trainer.cfg.epochs}: loss "
                       f"{record['loss']:.4f}{val} ({record['seconds']:.1f} s)", sys.stdout)

    def after_train(self, trainer) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.writer is not None:
            self.writer.close()


__all__ = ["Hooks", "Callbacks", "CameraBranchStats", "NonFiniteLossGuard", "NonFiniteLossError",
           "Validation", "EpochTimer", "BestCheckpoint", "Checkpoint", "Logging", "better",
           "write_metrics_csv", "metrics_columns", "tensorboard_writer", "validation_due",
           "validation_metrics", "CAMERA_KEYS_LOGGED", "METRICS_COLUMNS", "EMA_METRIC_COLUMNS"]
