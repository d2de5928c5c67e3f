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
``augment`` names the levers (:mod:`detector.data.recipe`: paste, reexpose, jitter, flip),
all drawn from those per-item generators.
With ``per_image_sampling`` (always on under ``torchrun``) the loss samplers instead draw
per image from a seed of ``(seed, epoch, position)`` (:mod:`detector.model.sampling`), so
that one process and N processes sample alike. A run killed at any point and resumed with ``resume=True``
restarts the unfinished epoch from ``last.pt`` and ends with bit-identical weights. Under
``torchrun`` the run is split across processes (:mod:`detector.engine.distributed`);
``amp`` trains under autocast (:mod:`detector.engine.train_step`).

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

The defaults follow the paper: batch 4, lr 0.002, 500 epochs, SGD (momentum 0.9 and weight
decay 1e-4 are torchvision's detection reference values; the paper gives none). The step
schedule divides the lr by 10 at 2/3 and 8/9 of the epochs (Detectron's 1x schedule).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from rawsight_format.atomic import atomic_write_text

from ..errors import InputError
from ..model.sampling import with_sampling_seed
from .anchor_fit import fit_anchors, training_box_samples  # noqa: F401
from .camera_branch import camera_branch_stats, param_groups
from .distributed import (
    barrier,
    broadcast,
    context_from_env,
    gathered_inference,
    init_distributed,
    plan_epoch,
    reduce_mean,
    shutdown,
    wrap_model,
)
from .train_step import Stepper, cpu_has_native_bf16, prepare_model

LOSS_KEYS = ("loss_classifier", "loss_box_reg", "loss_objectness", "loss_rpn_box_reg")
METRIC_KEYS = ("map_50", "map_75", "map")
#: Per-epoch means of the camera branch's training statistics (raw-cam; see camera_branch_stats).
CAMERA_KEYS_LOGGED = ("camera_grad_norm", "gate_min", "gate_mean", "gate_max")
#: Settings ``--resume`` may change (the rest must match the saved run).
RESUMABLE_OVERRIDES = ("epochs", "workers", "device", "progress", "val_every")


class NonFiniteLossError(InputError):
    """Training stopped: a loss became NaN or infinite (the message says where)."""


@dataclass
class TrainConfig:
    """One training job. ``None`` fields are resolved by :meth:`resolved`."""

    data: list[str]
    out: str
    model: str = "raw-cam"                  # rgb | raw | raw-cam
    representation: str | None = None       # rgb | mosaic | packed (None: the kind's default)
    val: list[str] | None = None
    epochs: int = 500
    batch: int = 4
    lr: float = 0.002
    momentum: float = 0.9
    weight_decay: float = 1e-4
    schedule: str = "step"                  # step | cosine
    lr_steps: list[int] | None = None       # step schedule: epochs where lr *= lr_gamma
    lr_gamma: float = 0.1
    warmup_iters: int | None = None         # None: min(500, one epoch's steps)
    warmup_factor: float = 0.001
    backbone: str = "resnet50"
    backbone_weights: str | None = None
    gate: str = "multiply"
    attention: bool = True
    model_options: dict[str, Any] = field(default_factory=dict)  # other ModelConfig knobs
    fit_image_stats: bool = True            # raw kinds: image_mean/std from the training data
    augment: str = "flip"                   # none | set of paste,reexpose,jitter,flip
    augment_options: dict[str, Any] = field(default_factory=dict)  # detector.data.recipe
    train_difficult: bool = False           # True: VOC-difficult (iscrowd) boxes join the losses
    camera_lr_factor: float = 10.0          # raw-cam: the camera branch's lr / the base lr
    fill_policy: str = "error"              # missing camera settings: error | median
    seed: int = 0
    workers: int = 0
    device: str = "auto"
    val_every: int = 1
    best_metric: str = "map_50"
    grad_clip: float | None = None
    progress: bool = True
    init_checkpoint: str | None = None      # fine-tuning: start from this checkpoint's model
    samples_per_epoch: int | None = None    # weighted mixes: draws per epoch (None: the mix's size)
    amp: bool = False                       # autocast: bf16 on the CPU, fp16 + GradScaler on CUDA
    per_image_sampling: bool = False        # RPN/RoI samples per image from (seed, epoch, position)
    ema_decay: float | None = None          # weight averaging (detector.engine.ema); None: off
    ema_warmup_steps: int = 300             # EMA warm-up: decay * (1 - exp(-updates / this))

    def resolved(self, steps_per_epoch: int) -> "TrainConfig":
        """A copy with every ``None`` default made explicit and all values checked."""
        c = dataclasses.replace(self, data=list(self.data),
                                val=list(self.val) if self.val else None,
                                model_options=dict(self.model_options))
        if c.model not in ("rgb", "raw", "raw-cam"):
            raise InputError(f"--model must be rgb, raw or raw-cam, got {c.model!r}")
        if c.representation is None:
            c.representation = "rgb" if c.model == "rgb" else "mosaic"
        for name in ("epochs", "batch", "val_every"):
            if int(getattr(c, name)) < 1:
                raise InputError(f"--{name.replace('_', '-')} must be a positive integer")
        if not (math.isfinite(c.lr) and c.lr > 0):
            raise InputError(f"--lr must be a positive number, got {c.lr}")
        if c.schedule not in ("step", "cosine"):
            raise InputError(f"--schedule must be step or cosine, got {c.schedule!r}")
        if c.lr_steps is None:
            c.lr_steps = sorted({max(1, round(c.epochs * 2 / 3)), max(1, round(c.epochs * 8 / 9))})
        c.lr_steps = [int(s) for s in c.lr_steps]
        if c.warmup_iters is None:
            c.warmup_iters = int(min(500, steps_per_epoch))
        if c.warmup_iters < 0:
            raise InputError("--warmup-iters must be >= 0")
        from ..data.recipe import AugmentOptions, parse_augment  # issue 21, levers 1-3

        c.augment = parse_augment(c.augment)
        c.augment_options = dict(c.augment_options or {})
        AugmentOptions.from_dict(c.augment_options)
        if c.best_metric not in METRIC_KEYS:
            raise InputError(f"best_metric must be one of {METRIC_KEYS}")
        if c.workers < 0:
            raise InputError("--workers must be >= 0")
        if c.ema_decay is not None and not (math.isfinite(c.ema_decay) and 0 < c.ema_decay < 1):
            raise InputError(f"--ema-decay must be in (0, 1), got {c.ema_decay}")
        if int(c.ema_warmup_steps) < 0:
            raise InputError("--ema-warmup-steps must be >= 0")
        if not (math.isfinite(c.camera_lr_factor) and c.camera_lr_factor > 0):
            raise InputError(f"--camera-lr-factor must be a positive number, got "
                             f"{c.camera_lr_factor}")
        return c

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "TrainConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


@dataclass
class TrainResult:
    out: Path
    epochs_done: int
    iterations: int
    history: list[dict]
    best: dict | None
    last_checkpoint: Path
    best_checkpoint: Path | None


class Hooks:
    """Callbacks for tests and tools: ``on_step(epoch, step, losses)`` after every step,
    ``on_epoch_end(epoch, record)`` after an epoch's checkpoint is written (a true return
    value stops the run there, e.g. once a target mAP is reached)."""

    def on_step(self, epoch: int, step: int, losses: Mapping[str, float]) -> None:
        pass

    def on_epoch_end(self, epoch: int, record: Mapping[str, Any]) -> bool | None:
        return None


def lr_factor(iteration: int, *, steps_per_epoch: int, epochs: int, schedule: str,
              lr_steps: Sequence[int], lr_gamma: float, warmup_iters: int,
              warmup_factor: float) -> float:
    """Multiplier of the base lr at optimiser step ``iteration`` (0-based).

    >>> kw = dict(steps_per_epoch=10, epochs=9, schedule="step", lr_steps=[6, 8],
    ...           lr_gamma=0.1, warmup_iters=5, warmup_factor=0.001)
    >>> [round(lr_factor(i, **kw), 4) for i in (0, 5, 59, 60, 85)]
    [0.001, 1.0, 1.0, 0.1, 0.01]
    """
    if warmup_iters > 0 and iteration < warmup_iters:
        alpha = iteration / warmup_iters
        warm = warmup_factor * (1 - alpha) + alpha
    else:
        warm = 1.0
    if schedule == "cosine":
        total = max(1, steps_per_epoch * epochs)
        decay = 0.5 * (1 + math.cos(math.pi * min(iteration, total) / total))
    else:
        epoch = iteration // max(1, steps_per_epoch)
        decay = lr_gamma ** sum(1 for s in lr_steps if epoch >= s)
    return warm * decay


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


def fit_image_stats(dataset, max_images: int = 32, transform: str = "linear"
                    ) -> tuple[list[float], list[float]]:
    """Per-channel mean and std of up to ``max_images`` evenly spaced training images, after
    the model's ``input_transform``."""
    from ..model.input_transform import apply_input_transform

    n = len(dataset)
    idx = sorted({int(round(v)) for v in np.linspace(0, n - 1, min(n, max_images))})
    sums = sq = None
    count = 0
    for i in idx:
        img = apply_input_transform(dataset[i][0], transform).double()
        c = img.shape[0]
        flat = img.reshape(c, -1)
        s, q = flat.sum(1), (flat * flat).sum(1)
        sums = s if sums is None else sums + s
        sq = q if sq is None else sq + q
        count += flat.shape[1]
    mean = sums / count
    std = (sq / count - mean * mean).clamp_min(1e-12).sqrt().clamp_min(1e-3)
    return [float(v) for v in mean], [float(v) for v in std]


def _write_csv(path: Path, history: list[dict]) -> None:
    from .ema import EMA_METRIC_COLUMNS

    ema_cols = [k for k in EMA_METRIC_COLUMNS if any(k in rec for rec in history)]
    cols = ["epoch", "iterations", "lr", "loss", *LOSS_KEYS, *(f"val_{k}" for k in METRIC_KEYS),
            *ema_cols, *CAMERA_KEYS_LOGGED, "seconds", "val_seconds"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for rec in history:
        w.writerow({k: ("" if rec.get(k) is None else rec.get(k)) for k in cols})
    atomic_write_text(path, buf.getvalue())


def _dump_yaml(obj) -> str:
    import yaml

    return yaml.safe_dump(obj, sort_keys=False, default_flow_style=None)


def _check_resume(saved: dict, cfg: TrainConfig, given: set[str] | None) -> TrainConfig:
    """The saved config with the allowed overrides of ``cfg`` applied."""
    new = TrainConfig.from_dict(saved)
    mine = cfg.to_dict()
    for key in (given if given is not None else set(mine)):
        if key in ("out",) or key not in mine:
            continue
        if key in RESUMABLE_OVERRIDES:
            setattr(new, key, mine[key])
        elif given is not None and mine[key] != saved.get(key):
            raise InputError(f"--resume: {key} was {saved.get(key)!r} in the saved run, not "
                             f"{mine[key]!r}; resume with the run's own settings (only "
                             f"{', '.join(RESUMABLE_OVERRIDES)} may change)")
    return new


def _model_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    kw = dict(cfg.model_options)
    kw.update(backbone=cfg.backbone, representation=cfg.representation, gate=cfg.gate,
              attention=cfg.attention)
    return kw


def _init_model(cfg: TrainConfig):
    """The model of ``cfg.init_checkpoint`` (architecture, input and camera normalisation,
    weights) for fine-tuning; it must be ``cfg.model`` on ``cfg.representation``."""
    from ..checkpoint import model_from_checkpoint

    model = model_from_checkpoint(cfg.init_checkpoint)
    if (model.kind, model.representation) != (cfg.model, cfg.representation):
        raise InputError(f"{cfg.init_checkpoint}: a {model.kind} model on {model.representation} "
                         f"input cannot start a {cfg.model} run on {cfg.representation}")
    return model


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
    import torch

    from rawsight_format.jsonio import write_report_json

    from ..checkpoint import load_checkpoint, restore_rng, rng_state, save_checkpoint
    from ..data.camera import CameraStats
    from ..data.dataset import collate
    from ..device import resolve_device
    from ..model import build_model
    from .evaluate import evaluate_detections

    hooks = hooks or Hooks()
    ctx = context_from_env()
    if ctx.enabled and not cfg.per_image_sampling:  # ranks must sample as one process would
        cfg = dataclasses.replace(cfg, per_image_sampling=True)
    out = Path(cfg.out)
    last_path, best_path = out / "last.pt", out / "best.pt"
    ckpt = None
    if last_path.exists():
        if not resume:
            raise InputError(f"{out} already holds a run ({last_path.name}); pass --resume to "
                             "continue it or choose another --out")
        ckpt = load_checkpoint(last_path)
        if "optimizer" not in ckpt or "rng" not in ckpt or not ckpt.get("train_config"):
            raise InputError(f"{last_path}: has no optimiser/RNG state; cannot resume from it")
        cfg = _check_resume(ckpt["train_config"], cfg, given)

    # -- data ----------------------------------------------------------------------------
    representation = cfg.representation or ("rgb" if cfg.model == "rgb" else "mosaic")
    if datasets is not None:
        train_ds, weights, mix, val_ds = datasets
    else:
        from ..data.recipe import augmentation_notes, train_transforms
        from ..data.spec import build_dataset

        transforms = train_transforms(cfg.augment, cfg.augment_options)  # issue 21, levers 1-3
        train_ds, weights, mix = build_dataset(cfg.data, representation, transforms=transforms,
                                               fill_policy=cfg.fill_policy, seed=cfg.seed)
        for note in augmentation_notes(train_ds, cfg.augment) if ctx.is_main else ():
            print(f"note: {note}", flush=True)
        val_ds = None
        if cfg.val:
            val_ds, _, _ = build_dataset(cfg.val, representation, fill_policy=cfg.fill_policy)
    if len(train_ds) == 0:
        raise InputError("the training data selects no items")
    if getattr(train_ds, "representation", representation) != representation:
        raise InputError(f"training data is {train_ds.representation!r}, the model wants "
                         f"{representation!r}")
    if cfg.samples_per_epoch is not None and (weights is None or int(cfg.samples_per_epoch) < 1):
        raise InputError("samples_per_epoch needs a weighted mix of datasets and a positive count")
    draws = int(cfg.samples_per_epoch or len(train_ds))
    steps_per_epoch = math.ceil(draws / cfg.batch)
    cfg = cfg.resolved(steps_per_epoch)
    device = resolve_device(cfg.device)
    import torch.distributed as dist

    owns_group = ctx.enabled and not dist.is_initialized()  # else an experiment holds it
    device = init_distributed(ctx, device, cfg.batch)

    # -- model, optimiser, schedule ------------------------------------------------------
    torch.manual_seed(cfg.seed)
    anchor_record = None
    if ckpt is not None:
        stats = CameraStats.from_dict(ckpt["camera_stats"]) if ckpt.get("camera_stats") else None
        from ..checkpoint import model_from_checkpoint

        model = model_from_checkpoint(ckpt)
    elif cfg.init_checkpoint:  # fine-tuning: that model as it is, a fresh optimiser
        model = _init_model(cfg)
    else:
        stats = CameraStats.fit(train_ds.camera_vectors())
        kw = _model_kwargs(cfg)
        if cfg.model != "rgb" and cfg.fit_image_stats and "image_mean" not in kw:
            kw["image_mean"], kw["image_std"] = fit_image_stats(
                train_ds, transform=kw.get("input_transform", "linear"))
        if kw.get("anchor_sizes") is None:
            anchor_record = fit_anchors(cfg, train_ds, kw)
            kw["anchor_sizes"] = anchor_record["sizes"]
            if cfg.progress and ctx.is_main:
                print(f"anchors fitted to {anchor_record['boxes']} training boxes: sizes "
                      f"{[v[0] for v in anchor_record['sizes']]} px, coverage (best anchor "
                      f"IoU >= 0.5) {anchor_record['coverage']:.1%} (default sizes "
                      f"{anchor_record['default_coverage']:.1%})", flush=True)
        torch.manual_seed(cfg.seed)
        model = build_model(cfg.model, camera_stats=stats,
                            backbone_weights=cfg.backbone_weights, **kw)
    prepare_model(model, device, cfg.amp)
    params = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.SGD(param_groups(model, cfg), lr=cfg.lr, momentum=cfg.momentum,
                                weight_decay=cfg.weight_decay)
    sched_kw = dict(steps_per_epoch=steps_per_epoch, epochs=cfg.epochs, schedule=cfg.schedule,
                    lr_steps=cfg.lr_steps, lr_gamma=cfg.lr_gamma, warmup_iters=cfg.warmup_iters,
                    warmup_factor=cfg.warmup_factor)
    scheduler = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda it: lr_factor(it, **sched_kw))
    stepper = Stepper(wrap_model(model, ctx, device), optimizer, scheduler, params,
                      device=device, amp=cfg.amp, grad_clip=cfg.grad_clip)
    history: list[dict] = []
    best: dict | None = None
    start_epoch, iteration = 0, 0
    if ckpt is not None:
        optimizer.load_state_dict(ckpt["optimizer"])
        scheduler.load_state_dict(ckpt["scheduler"])
        restore_rng(ckpt["rng"])
        stepper.load_state_dict(ckpt)
        history, best = list(ckpt.get("history") or []), ckpt.get("best")
        start_epoch, iteration = int(ckpt["epoch"]), int(ckpt["iteration"])
    else:
        torch.manual_seed(cfg.seed)
    from .ema import EmaTracker  # issue 21, lever 4: weight averaging (None when off)

    ema = EmaTracker.for_run(cfg, model, ckpt)

    # -- run folder (rank 0 writes every file) --------------------------------------------
    train_cfg = cfg.to_dict()
    writer = None
    if ctx.is_main:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "config.yaml", _dump_yaml({"train": train_cfg,
                                                           "model": dict(model.config)}))
        write_report_json(out / "camera_stats.json", model.camera_stats.to_dict()
                          if model.camera_stats is not None else None)
        write_report_json(out / "data_mix.json", mix)
        if anchor_record is not None:
            write_report_json(out / "anchors.json", anchor_record)
        writer = _tensorboard(out / "tb", purge_step=iteration)
    progress = cfg.progress and ctx.is_main
    if progress and cfg.amp and device.type == "cpu" and cpu_has_native_bf16() is False:
        print("note: --amp on a CPU without native bfloat16 (AVX512-BF16 or AMX) is emulated "
              "and much slower than float32 here", flush=True)
    last_good = start_epoch if ckpt is not None else None

    from tqdm import tqdm

    try:
        for epoch in range(start_epoch, cfg.epochs):
            t0 = time.time()
            if hasattr(train_ds, "set_epoch"):
                train_ds.set_epoch(epoch)
            order = epoch_order(draws if weights is not None else len(train_ds), epoch,
                                cfg.seed, weights)
            plan = plan_epoch(order, cfg.batch, ctx)
            loader = torch.utils.data.DataLoader(
                train_ds, batch_sampler=[s["indices"] for s in plan], num_workers=cfg.workers,
                collate_fn=collate,
                generator=torch.Generator().manual_seed(int(cfg.seed) * 7919 + epoch))
            model.train()
            sums = {k: 0.0 for k in LOSS_KEYS}
            sums["loss"] = 0.0
            steps = 0
            bar = tqdm(loader, desc=f"epoch {epoch + 1}/{cfg.epochs}", disable=not progress,
                       leave=False, dynamic_ncols=True)
            for step, (images, targets, cameras) in enumerate(bar):
                images = [im.to(device) for im in images]
                if cfg.train_difficult:
                    targets = [as_ordinary_boxes(t) for t in targets]
                targets = [{k: v.to(device) for k, v in t.items()} for t in targets]
                if cfg.per_image_sampling:
                    targets = [with_sampling_seed(t, cfg.seed, epoch, pos)
                               for t, pos in zip(targets, plan[step]["positions"])]
                losses = stepper.forward(images, cameras.to(device), targets)
                loss = sum(losses.values())
                values = {k: float(v.detach()) for k, v in losses.items()}
                values["loss"] = float(loss.detach())
                values = reduce_mean(values, plan[step]["weight"], ctx)
                loss_value = values.pop("loss")
                if not math.isfinite(loss_value):
                    bad = ", ".join(f"{k}={v:g}" for k, v in values.items())
                    ids = [int(t["image_id"]) for t in targets]
                    kept = (f"the last good checkpoint is {last_path} (after epoch {last_good})"
                            if last_good is not None else "no checkpoint was written yet")
                    raise NonFiniteLossError(
                        f"training stopped: non-finite loss ({bad}) at epoch {epoch + 1}, "
                        f"step {step + 1} (image_ids {ids}); {kept}; try a lower --lr or "
                        "check those images")
                stepper.backward(loss * plan[step]["weight"] if ctx.enabled else loss)
                branch = camera_branch_stats(model, cameras.to(device))
                stepper.step()
                if ema is not None:  # lever 4
                    ema.after_step(model)
                iteration += 1
                steps += 1
                for k in LOSS_KEYS:
                    sums[k] += values.get(k, 0.0)
                for k, v in branch.items():
                    sums[k] = sums.get(k, 0.0) + v
                sums["loss"] += loss_value
                if writer is not None:
                    writer.add_scalar("train/loss", loss_value, iteration)
                    for k, v in values.items():
                        writer.add_scalar(f"train/{k}", v, iteration)
                    writer.add_scalar("train/lr", optimizer.param_groups[0]["lr"], iteration)
                    for k, v in branch.items():
                        writer.add_scalar(f"camera/{k}", v, iteration)
                bar.set_postfix(loss=f"{loss_value:.3f}",
                                lr=f"{optimizer.param_groups[0]['lr']:.2e}")
                hooks.on_step(epoch, step, values)
            record: dict[str, Any] = {"epoch": epoch + 1, "iterations": iteration,
                                      "lr": optimizer.param_groups[0]["lr"]}
            record.update({k: sums[k] / max(1, steps) for k in ("loss", *LOSS_KEYS)})
            record.update({k: sums[k] / max(1, steps) for k in CAMERA_KEYS_LOGGED if k in sums})
            if val_ds is not None and ((epoch + 1) % cfg.val_every == 0
                                       or epoch + 1 == cfg.epochs):
                t_val = time.time()
                found = gathered_inference(model, val_ds, ctx, device=device,
                                           batch_size=cfg.batch, workers=cfg.workers)
                if found is not None:  # rank 0
                    gts, dets, cams = found
                    m = evaluate_detections(gts, dets, cameras=cams)
                    for k in METRIC_KEYS:
                        record[f"val_{k}"] = m["overall"][k]
                if ema is not None:  # lever 4: the averaged weights on the same data
                    record.update(ema.validate(model, lambda m: _validation_metrics(
                        m, val_ds, ctx, device, cfg)))
                if found is not None:
                    record["val_seconds"] = round(time.time() - t_val, 3)
                record = broadcast(record, ctx)
            record["seconds"] = round(time.time() - t0, 3)
            history.append(record)
            improved = _better(record, best, cfg.best_metric, val_ds is not None)
            if improved:
                best = dict(record)
            ckpt_state = dict(train_config=train_cfg, history=history, best=best,
                              epoch=epoch + 1, iteration=iteration)
            if improved and ctx.is_main:
                save_checkpoint(best_path, model, **ckpt_state)
            if ema is not None and ctx.is_main:  # lever 4: ema.pt, best-ema.pt
                ema.save(out, model, record, save_checkpoint, **ckpt_state)
            if ctx.is_main:
                extra = {**stepper.state_dict(), **(ema.checkpoint_extra() if ema else {})}
                save_checkpoint(last_path, model, optimizer=optimizer, scheduler=scheduler,
                                rng=rng_state(), extra=extra, **ckpt_state)
                _write_csv(out / "metrics.csv", history)
            barrier(ctx)
            last_good = epoch + 1
            if writer is not None:
                for k, v in record.items():
                    if k not in ("epoch", "iterations") and v is not None:
                        writer.add_scalar(f"epoch/{k}", v, epoch + 1)
                writer.flush()
            if progress:
                val = "".join(f" val {k} {record[f'val_{k}']:.3f}" for k in METRIC_KEYS
                              if record.get(f"val_{k}") is not None)
                tqdm.write(f"epoch {epoch + 1}/{cfg.epochs}: loss {record['loss']:.4f}{val} "
                           f"({record['seconds']:.1f} s)")
            if hooks.on_epoch_end(epoch, record):
                break
    finally:
        if writer is not None:
            writer.close()
        if owns_group:
            shutdown(ctx)
    return TrainResult(out=out, epochs_done=len(history), iterations=iteration, history=history,
                       best=best, last_checkpoint=last_path,
                       best_checkpoint=best_path if best_path.exists() else None)


def _validation_metrics(model, val_ds, ctx, device, cfg) -> dict | None:
    """mAP of ``model`` on the validation data (``None`` on ranks other than 0)."""
    from .evaluate import evaluate_detections

    found = gathered_inference(model, val_ds, ctx, device=device, batch_size=cfg.batch,
                               workers=cfg.workers)
    if found is None:
        return None
    gts, dets, cams = found
    m = evaluate_detections(gts, dets, cameras=cams)
    return {k: m["overall"][k] for k in METRIC_KEYS}


def _better(record: dict, best: dict | None, metric: str, has_val: bool) -> bool:
    if has_val:
        v = record.get(f"val_{metric}")
        if v is None:
            return False
        b = None if best is None else best.get(f"val_{metric}")
        return b is None or v > b
    return best is None or record["loss"] < best["loss"]


def _tensorboard(log_dir: Path, purge_step: int):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard is a dependency; without it the run still trains
        return None
    return SummaryWriter(log_dir=str(log_dir), purge_step=purge_step or None)


__all__ = ["TrainConfig", "TrainResult", "Hooks", "NonFiniteLossError", "train", "lr_factor",
           "epoch_order", "fit_image_stats", "param_groups", "camera_branch_stats", "fit_anchors",
           "as_ordinary_boxes"]

