"""Training: SGD with momentum and weight decay, linear warm-up, step or cosine decay.

:func:`train` runs one training job described by a :class:`TrainConfig` into a run folder::

    runs/NAME/
      config.yaml          the resolved training config + model config (what to rerun)
      camera_stats.json    the camera normalisation fitted on the training data
      data_mix.json        the datasets of the mix (specs, counts, sampling probabilities)
      metrics.csv          one row per epoch: losses, lr, validation mAP, camera-branch
                           statistics, seconds (the epoch's, validation included) and
                           val_seconds (the validation's part)
      anchors.json         the fitted anchor sizes and their coverage of the training boxes
      tb/                  TensorBoard logs (per-step losses and lr, per-epoch metrics)
      last.pt              checkpoint after the last finished epoch (model, optimiser,
                           scheduler, RNG states, history): what --resume continues
      best.pt              weights-only checkpoint of the best epoch (validation
                           ``best_metric``, or the lowest mean training loss without --val)
      ema.pt, best-ema.pt  with ``ema_decay``: the weight average after the last epoch and
                           at its best validation (:mod:`detector.engine.ema`)

Reproducibility (same seed, same bytes on the CPU): the data order of epoch ``e`` is a
permutation (or, for weighted mixes, a weighted draw) from a ``torch.Generator`` seeded
with ``(seed, e)``; augmentation draws from per-item numpy generators seeded with
``(seed, e, index)`` (:class:`detector.data.dataset.RawDetectionDataset`); torch's global
RNG (used by torchvision's RPN/RoI samplers) is seeded once and saved in every checkpoint.
``augment`` names the levers (:mod:`detector.data.recipe`: paste, reexpose, gain, jitter,
flip),
all drawn from those per-item generators.
With ``per_image_sampling`` (always on under ``torchrun``) the loss samplers instead draw
per image from a seed of ``(seed, epoch, position)`` (:mod:`detector.model.sampling`), so
that one process and N processes sample alike. A run killed at any point and resumed with ``resume=True``
restarts the unfinished epoch from ``last.pt`` and ends with bit-identical weights. Under
``torchrun`` the run is split across processes (:mod:`detector.engine.distributed`);
``amp`` trains under autocast (:mod:`detector.engine.train_step`).

The loop is :class:`DetectorTrainer` (:mod:`detector.engine.trainer`: a step is the
:class:`~detector.engine.train_step.Stepper`'s forward, backward and optimiser step); logging,
validation, checkpoints and the rest are its hooks (:mod:`detector.engine.hooks`). The
settings and the lr schedule are :mod:`detector.engine.config`.

Boxes marked difficult (``iscrowd``; evaluation ignores them) are ignore regions in both
samplers: anchors and proposals on them are neither positive nor negative
(:mod:`detector.model.ignore_regions`); ``train_difficult`` makes them ordinary boxes.

Anchors: unless the model options give ``anchor_sizes``, they are fitted to the training
boxes as the model sees them (after packing) by :func:`detector.model.anchors.fit_anchor_sizes`;
the chosen sizes and their coverage go to ``anchors.json`` and into the saved model config.

The camera branch (``raw-cam``) has its own parameter group: ``camera_lr_factor`` times
the base lr, and no weight decay on its gate (``alpha`` or the FiLM head), which starts at
zero so that raw-cam starts equal to raw; weight decay would pull it back to the identity.
Its gradient norm and the spread of its gate (min / mean / max over channels and images)
are logged per step to TensorBoard and per epoch to ``metrics.csv``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rawsight_format.atomic import atomic_write_text

from ..errors import InputError
from ..model.sampling import with_sampling_seed
from .anchor_fit import fit_anchors
from .camera_branch import camera_branch_stats, param_groups
from .config import (
    METRIC_KEYS,
    RESUMABLE_OVERRIDES,
    TrainConfig,
    lr_factor,
    resume_config,
    schedule_of,
)
from .distributed import (
    DistContext,
    check_global_batch,
    context_from_env,
    joined,
    plan_epoch,
    reduce_mean,
    wrap_model,
)
from .hooks import (
    CAMERA_KEYS_LOGGED,
    BestCheckpoint,
    Callbacks,
    CameraBranchStats,
    Checkpoint,
    EpochTimer,
    Hooks,
    Logging,
    NonFiniteLossError,
    NonFiniteLossGuard,
    Validation,
)
from .train_step import Stepper, prepare_model
from .trainer import LOSS_KEYS, HookBase, TrainerBase


@dataclass
class TrainResult:
    out: Path
    epochs_done: int
    iterations: int
    history: list[dict]
    best: dict | None
    last_checkpoint: Path
    best_checkpoint: Path | None


def epoch_order(n: int, epoch: int, seed: int, weights=None) -> list[int]:
    """The item order of one epoch: a permutation, or ``n`` weighted draws for a mix.

    >>> epoch_order(5, 0, 0) == epoch_order(5, 0, 0), epoch_order(5, 0, 0) != epoch_order(5, 1, 0)
    (True, True)
    """
    import torch

    g = torch.Generator()
    g.manual_seed(int(seed) * 1_000_003 + int(epoch))
    if weights is None:
        return torch.randperm(n, generator=g).tolist()
    return torch.multinomial(weights, n, replacement=True, generator=g).tolist()


def as_ordinary_boxes(target: dict) -> dict:
    """The target with its difficult (``iscrowd``) boxes made ordinary training boxes."""
    out = dict(target)
    if "iscrowd" in out:
        out["iscrowd"] = out["iscrowd"].new_zeros(out["iscrowd"].shape)
    return out


def fit_image_stats(dataset, max_images: int = 32, transform: str = "linear",
                    level_percentile: float | None = None) -> tuple[list[float], list[float]]:
    """Per-channel mean and std of up to ``max_images`` evenly spaced training images, after
    the model's level normalisation and ``input_transform`` (what the network sees)."""
    from ..model.input_transform import model_input

    n = len(dataset)
    idx = sorted({int(round(v)) for v in np.linspace(0, n - 1, min(n, max_images))})
    sums = sq = None
    count = 0
    for i in idx:
        img = model_input(dataset[i][0], transform, level_percentile).double()
        c = img.shape[0]
        flat = img.reshape(c, -1)
        s, q = flat.sum(1), (flat * flat).sum(1)
        sums = s if sums is None else sums + s
        sq = q if sq is None else sq + q
        count += flat.shape[1]
    mean = sums / count
    std = (sq / count - mean * mean).clamp_min(1e-12).sqrt().clamp_min(1e-3)
    return [float(v) for v in mean], [float(v) for v in std]


class DetectorTrainer(TrainerBase):
    """The trainer of one ``detector train`` job: its step (:meth:`run_step`) is the
    :class:`~detector.engine.train_step.Stepper`'s; an epoch's batches are the seeded
    :func:`epoch_order` cut into this rank's share (:func:`~.distributed.plan_epoch`).

    Besides :class:`~.trainer.TrainerBase`'s state, hooks read ``cfg`` (resolved),
    ``train_config`` (its dict, saved in checkpoints), ``ctx``, ``device``, ``stepper``,
    ``steps_per_epoch``, the step's ``batch_targets`` / ``batch_cameras`` (on ``device``)
    and ``checkpointed_epoch`` (the last epoch in ``last.pt``, ``None`` before one)."""

    def __init__(self, cfg: TrainConfig, model, optimizer, scheduler, hooks: list[HookBase], *,
                 ctx: DistContext, device, train_ds, weights, steps_per_epoch: int) -> None:
        super().__init__(model, optimizer, scheduler, hooks)
        self.cfg, self.train_config = cfg, cfg.to_dict()
        self.ctx, self.device = ctx, device
        self.train_ds, self.weights, self.steps_per_epoch = train_ds, weights, steps_per_epoch
        params = [p for p in model.parameters() if p.requires_grad]
        self.stepper = Stepper(wrap_model(model, ctx, device), optimizer, scheduler, params,
                               device=device, amp=cfg.amp, grad_clip=cfg.grad_clip)
        self.checkpointed_epoch: int | None = None
        self.batch_targets: list[dict] = []
        self.batch_cameras = None

    def epoch_batches(self, epoch: int):
        """``(plan step, (images, targets, cameras))`` of every step of ``epoch``."""
        import torch

        from ..data.dataset import collate

        cfg, ds = self.cfg, self.train_ds
        if hasattr(ds, "set_epoch"):
            ds.set_epoch(epoch)
        draws = int(cfg.samples_per_epoch or len(ds)) if self.weights is not None else len(ds)
        plan = plan_epoch(epoch_order(draws, epoch, cfg.seed, self.weights), cfg.batch, self.ctx)
        loader = torch.utils.data.DataLoader(
            ds, batch_sampler=[s["indices"] for s in plan], num_workers=cfg.workers,
            collate_fn=collate,
            generator=torch.Generator().manual_seed(int(cfg.seed) * 7919 + epoch))
        self.model.train()
        return zip(plan, loader)

    def run_step(self, batch) -> None:
        """Forward, the loss reduced over ranks, backward (weighted by the rank's share of
        the global batch), the optimiser step."""
        plan_step, (images, targets, cameras) = batch
        cfg, device = self.cfg, self.device
        images = [im.to(device) for im in images]
        if cfg.train_difficult:
            targets = [as_ordinary_boxes(t) for t in targets]
        targets = [{k: v.to(device) for k, v in t.items()} for t in targets]
        if cfg.per_image_sampling:
            targets = [with_sampling_seed(t, cfg.seed, self.epoch, pos)
                       for t, pos in zip(targets, plan_step["positions"])]
        self.batch_targets, self.batch_cameras = targets, cameras.to(device)
        losses = self.stepper.forward(images, self.batch_cameras, targets)
        loss = sum(losses.values())
        values = {k: float(v.detach()) for k, v in losses.items()}
        values["loss"] = float(loss.detach())
        values = reduce_mean(values, plan_step["weight"], self.ctx)
        self.step_loss, self.step_values = values.pop("loss"), values
        self.call("after_forward")
        self.stepper.backward(loss * plan_step["weight"] if self.ctx.enabled else loss)
        self.call("after_backward")
        self.stepper.step()
        self.iteration += 1

    def resume(self, ckpt: dict[str, Any]) -> int:
        """Optimiser, schedule, RNG, scaler, progress and hook states of ``ckpt``; returns
        the epoch to continue from."""
        from ..checkpoint import restore_rng

        self.optimizer.load_state_dict(ckpt["optimizer"])
        self.scheduler.load_state_dict(ckpt["scheduler"])
        restore_rng(ckpt["rng"])
        self.stepper.load_state_dict(ckpt)
        self.checkpointed_epoch = self.load_progress(ckpt)
        return self.checkpointed_epoch


def open_run(cfg: TrainConfig, resume: bool, given: set[str] | None, ctx: DistContext
             ) -> tuple[TrainConfig, dict | None]:
    """``cfg`` (the saved run's when resuming) and the ``last.pt`` to resume, if any."""
    from ..checkpoint import load_checkpoint

    if ctx.enabled and not cfg.per_image_sampling:  # ranks must sample as one process would
        cfg = dataclasses.replace(cfg, per_image_sampling=True)
    last_path = Path(cfg.out) / "last.pt"
    if not last_path.exists():
        return cfg.resolved(), None
    if not resume:
        raise InputError(f"{cfg.out} already holds a run ({last_path.name}); pass --resume to "
                         "continue it or choose another --out")
    ckpt = load_checkpoint(last_path)
    if "optimizer" not in ckpt or "rng" not in ckpt or not ckpt.get("train_config"):
        raise InputError(f"{last_path}: has no optimiser/RNG state; cannot resume from it")
    return resume_config(ckpt["train_config"], cfg, given).resolved(), ckpt


def load_data(cfg: TrainConfig, datasets: tuple | None, announce: bool = False):
    """``(train_ds, weights, mix, val_ds)``: ``datasets`` as given, or built from
    ``cfg.data`` / ``cfg.val`` on ``cfg.representation`` with the training augmentation
    ``cfg.augment`` (:mod:`detector.data.recipe`; with ``announce``, a note for each lever
    the data leaves off); checked."""
    rep = cfg.representation
    if datasets is not None:
        train_ds, weights, mix, val_ds = datasets
    else:
        from ..data.recipe import augmentation_notes, train_transforms
        from ..data.spec import build_dataset

        transforms = train_transforms(cfg.augment, cfg.augment_options)
        train_ds, weights, mix = build_dataset(cfg.data, rep, transforms=transforms,
                                               fill_policy=cfg.fill_policy, seed=cfg.seed)
        for note in augmentation_notes(train_ds, cfg.augment) if announce else ():
            print(f"note: {note}", flush=True)
        val_ds = None
        if cfg.val:
            val_ds, _, _ = build_dataset(cfg.val, rep, fill_policy=cfg.fill_policy)
    if len(train_ds) == 0:
        raise InputError("the training data selects no items")
    if getattr(train_ds, "representation", rep) != rep:
        raise InputError(f"training data is {train_ds.representation!r}, the model wants "
                         f"{rep!r}")
    if cfg.samples_per_epoch is not None and (weights is None or int(cfg.samples_per_epoch) < 1):
        raise InputError("samples_per_epoch needs a weighted mix of datasets and a positive count")
    return train_ds, weights, mix, val_ds


def fine_tuning_model(cfg: TrainConfig):
    """The model of ``cfg.init_checkpoint`` (architecture, input and camera normalisation,
    weights) for fine-tuning; it must be ``cfg.model`` on ``cfg.representation``."""
    from ..checkpoint import model_from_checkpoint

    model = model_from_checkpoint(cfg.init_checkpoint)
    if (model.kind, model.representation) != (cfg.model, cfg.representation):
        raise InputError(f"{cfg.init_checkpoint}: a {model.kind} model on {model.representation} "
                         f"input cannot start a {cfg.model} run on {cfg.representation}")
    return model


def fresh_model_kwargs(cfg: TrainConfig, train_ds, announce: bool) -> tuple[dict, dict | None]:
    """:func:`~detector.model.build_model` keywords of a fresh run: the image statistics
    and anchor sizes fitted to the training data where the options leave them open; and
    the anchor fit's record (``anchors.json``) or ``None``."""
    from ..model import kind_spec

    kw = cfg.model_kwargs()
    if kind_spec(cfg.model).raw_input and cfg.fit_image_stats and "image_mean" not in kw:
        kw["image_mean"], kw["image_std"] = fit_image_stats(
            train_ds, transform=kw.get("input_transform", "linear"),
            level_percentile=kw.get("input_level_percentile"))
    anchor_record = None
    if kw.get("anchor_sizes") is None:
        anchor_record = fit_anchors(cfg, train_ds, kw)
        kw["anchor_sizes"] = anchor_record["sizes"]
        if announce:
            print(f"anchors fitted to {anchor_record['boxes']} training boxes: sizes "
                  f"{[v[0] for v in anchor_record['sizes']]} px, coverage (best anchor "
                  f"IoU >= 0.5) {anchor_record['coverage']:.1%} (default sizes "
                  f"{anchor_record['default_coverage']:.1%})", flush=True)
    return kw, anchor_record


def initial_model(cfg: TrainConfig, ckpt: dict | None, train_ds, announce: bool):
    """``(model, anchor record or None)``: the resumed run's model, the fine-tuning model,
    or a fresh one. Seeds torch's global RNG with ``cfg.seed`` (the only place); the model
    is built from a fork of it, so training draws from the seed itself."""
    import torch

    from ..checkpoint import model_from_checkpoint
    from ..data.camera import CameraStats
    from ..model import build_model

    kw, anchor_record = None, None
    if ckpt is None and not cfg.init_checkpoint:
        kw, anchor_record = fresh_model_kwargs(cfg, train_ds, announce)
    torch.manual_seed(cfg.seed)
    with torch.random.fork_rng(devices=[]):
        if ckpt is not None:
            model = model_from_checkpoint(ckpt)
        elif cfg.init_checkpoint:  # fine-tuning: that model as it is, a fresh optimiser
            model = fine_tuning_model(cfg)
        else:
            model = build_model(cfg.model, camera_stats=CameraStats.fit(train_ds.camera_vectors()),
                                backbone_weights=cfg.backbone_weights, **kw)
    return model, anchor_record


def write_run_folder(out: Path, cfg: TrainConfig, model, mix, anchor_record: dict | None) -> None:
    """``config.yaml``, ``camera_stats.json``, ``data_mix.json`` and ``anchors.json``."""
    import yaml

    from rawsight_format.jsonio import write_report_json

    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "config.yaml", yaml.safe_dump(
        {"train": cfg.to_dict(), "model": dict(model.config)}, sort_keys=False,
        default_flow_style=None))
    write_report_json(out / "camera_stats.json", model.camera_stats.to_dict()
                      if model.camera_stats is not None else None)
    write_report_json(out / "data_mix.json", mix)
    if anchor_record is not None:
        write_report_json(out / "anchors.json", anchor_record)


def standard_hooks(cfg: TrainConfig, ctx: DistContext, val_ds, hooks: Hooks | None
                   ) -> list[HookBase]:
    """The hooks of a ``detector train`` run, in their order (see :mod:`.hooks`)."""
    out = Path(cfg.out)
    chain: list[HookBase] = [CameraBranchStats(), NonFiniteLossGuard(out / "last.pt")]
    if val_ds is not None:
        chain.append(Validation(val_ds))
    if cfg.ema_decay is not None:  # after the validation (val_ema_* beside val_*)
        from .ema import EmaHook

        chain.append(EmaHook(out, cfg.ema_decay, cfg.ema_warmup_steps, cfg.best_metric, val_ds))
    chain += [EpochTimer(), BestCheckpoint(out / "best.pt", has_val=val_ds is not None),
              Checkpoint(out / "last.pt"), Logging(out, progress=cfg.progress and ctx.is_main)]
    if hooks is not None:
        chain.append(Callbacks(hooks))
    return chain


def build_trainer(cfg: TrainConfig, model, hooks: list[HookBase], *, ctx, device, train_ds,
                  weights, steps_per_epoch: int) -> DetectorTrainer:
    """The model on ``device``, SGD over its parameter groups, the lr schedule, the trainer."""
    import torch

    prepare_model(model, device, cfg.amp)
    optimizer = torch.optim.SGD(param_groups(model, cfg), lr=cfg.lr, momentum=cfg.momentum,
                                weight_decay=cfg.weight_decay)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, schedule_of(cfg, steps_per_epoch))
    return DetectorTrainer(cfg, model, optimizer, scheduler, hooks, ctx=ctx, device=device,
                           train_ds=train_ds, weights=weights, steps_per_epoch=steps_per_epoch)


def train(cfg: TrainConfig, *, resume: bool = False, given: set[str] | None = None,
          hooks: Hooks | None = None, datasets: tuple | None = None) -> TrainResult:
    """Train ``cfg.model`` on ``cfg.data`` into ``cfg.out`` (see the module doc).

    Args:
        resume: continue the run in ``cfg.out`` from its ``last.pt`` (a fresh start when
            there is none yet). The saved config is used; ``given`` names the settings the
            user passed explicitly, which must agree with it except
            :data:`RESUMABLE_OVERRIDES`.
        hooks: :class:`Hooks` callbacks.
        datasets: ``(train_dataset, weights, mix, val_dataset)`` to use instead of building
            them from ``cfg.data`` / ``cfg.val`` (tests, notebooks).

    Raises :class:`NonFiniteLossError` (keeping ``last.pt`` of the last good epoch) when a
    loss is not finite, :class:`InputError` for bad settings or data.
    """
    from ..device import resolve_device

    ctx = context_from_env()
    cfg, ckpt = open_run(cfg, resume, given, ctx)
    train_ds, weights, mix, val_ds = load_data(cfg, datasets, announce=ctx.is_main)
    steps_per_epoch = math.ceil(int(cfg.samples_per_epoch or len(train_ds)) / cfg.batch)
    cfg = cfg.resolved(steps_per_epoch)
    check_global_batch(ctx, cfg.batch)
    chain = standard_hooks(cfg, ctx, val_ds, hooks)
    with joined(ctx, resolve_device(cfg.device)) as device:
        model, anchor_record = initial_model(cfg, ckpt, train_ds, cfg.progress and ctx.is_main)
        trainer = build_trainer(cfg, model, chain, ctx=ctx, device=device, train_ds=train_ds,
                                weights=weights, steps_per_epoch=steps_per_epoch)
        start_epoch = trainer.resume(ckpt) if ckpt is not None else 0
        if ctx.is_main:
            write_run_folder(Path(cfg.out), cfg, model, mix, anchor_record)
        trainer.train(start_epoch, cfg.epochs)
    out = Path(cfg.out)
    return TrainResult(out=out, epochs_done=len(trainer.history), iterations=trainer.iteration,
                       history=trainer.history, best=trainer.best,
                       last_checkpoint=out / "last.pt",
                       best_checkpoint=out / "best.pt" if (out / "best.pt").exists() else None)


__all__ = ["TrainConfig", "TrainResult", "Hooks", "HookBase", "DetectorTrainer",
           "NonFiniteLossError", "train", "lr_factor", "epoch_order", "fit_image_stats",
           "param_groups", "camera_branch_stats", "fit_anchors", "as_ordinary_boxes",
           "LOSS_KEYS", "METRIC_KEYS", "CAMERA_KEYS_LOGGED", "RESUMABLE_OVERRIDES"]
