"""A training job's settings (:class:`TrainConfig`), their ``--set`` overrides and the lr schedule.

The defaults follow the paper: batch 4, lr 0.002, 500 epochs, SGD (momentum 0.9 and weight
decay 1e-4 are torchvision's detection reference values; the paper gives none). The step
schedule divides the lr by 10 at 2/3 and 8/9 of the epochs (Detectron's 1x schedule).

This module imports nothing of the engine: the training loop (:mod:`.train`), the anchor
fit (:mod:`.anchor_fit`) and the camera branch's parameter groups (:mod:`.camera_branch`)
all read it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from ..errors import InputError
from ..model.kinds import DEFAULT_KIND, kind_spec, kinds_phrase

METRIC_KEYS = ("map_50", "map_75", "map")
#: Settings ``--resume`` may change (the rest must match the saved run).
RESUMABLE_OVERRIDES = ("epochs", "workers", "device", "progress", "val_every")


@dataclass
class TrainConfig:
    """One training job. ``None`` fields are resolved by :meth:`resolved`."""

    data: list[str]
    out: str
    model: str = DEFAULT_KIND               # a kind of detector.model.kinds.KINDS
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

    def resolved(self, steps_per_epoch: int | None = None) -> "TrainConfig":
        """A copy with every ``None`` default made explicit and all values checked.

        ``warmup_iters`` needs one epoch's steps: without ``steps_per_epoch`` it stays as
        it is (call again once the data is known; resolving twice changes nothing).

        >>> c = TrainConfig(data=["d"], out="o", model="raw", epochs=9).resolved(10)
        >>> c.representation, c.lr_steps, c.warmup_iters
        ('mosaic', [6, 8], 10)
        >>> c.resolved(99) == c
        True
        """
        c = dataclasses.replace(self, data=list(self.data),
                                val=list(self.val) if self.val else None,
                                model_options=dict(self.model_options),
                                augment_options=dict(self.augment_options or {}))
        try:
            spec = kind_spec(c.model)
        except InputError:
            raise InputError(f"--model must be {kinds_phrase()}, got {c.model!r}") from None
        if c.representation is None:
            c.representation = spec.default_representation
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
        if c.warmup_iters is None and steps_per_epoch is not None:
            c.warmup_iters = int(min(500, steps_per_epoch))
        if c.warmup_iters is not None and c.warmup_iters < 0:
            raise InputError("--warmup-iters must be >= 0")
        from ..data.recipe import AugmentOptions, parse_augment  # issue 21, levers 1-3

        c.augment = parse_augment(c.augment)
        AugmentOptions.from_dict(c.augment_options)
        if c.best_metric not in METRIC_KEYS:
            raise InputError(f"best_metric must be one of {METRIC_KEYS}")
        if c.workers < 0:
            raise InputError("--workers must be >= 0")
        if c.ema_decay is not None and not (isinstance(c.ema_decay, (int, float))
                                            and math.isfinite(c.ema_decay)
                                            and 0 < c.ema_decay < 1):
            raise InputError(f"--ema-decay must be in (0, 1), got {c.ema_decay}")
        w = c.ema_warmup_steps
        if isinstance(w, bool) or not isinstance(w, int) or w < 0:
            raise InputError(f"--ema-warmup-steps must be an integer >= 0, got {w!r}")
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

    def model_kwargs(self) -> dict[str, Any]:
        """The :func:`detector.model.build_model` keywords of this job (kind aside)."""
        kw = dict(self.model_options)
        kw.update(backbone=self.backbone, representation=self.representation, gate=self.gate,
                  attention=self.attention)
        return kw


def resume_config(saved: Mapping[str, Any], cfg: TrainConfig,
                  given: set[str] | None) -> TrainConfig:
    """The saved run's config with the allowed overrides of ``cfg`` applied: ``given`` names
    the settings passed explicitly; they must match the saved run's, except
    :data:`RESUMABLE_OVERRIDES` (``None``: take those from ``cfg``, check nothing)."""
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


def schedule_of(cfg: TrainConfig, steps_per_epoch: int):
    """``iteration -> lr factor`` of a resolved ``cfg`` (for ``LambdaLR``)."""
    kw = dict(steps_per_epoch=steps_per_epoch, epochs=cfg.epochs, schedule=cfg.schedule,
              lr_steps=cfg.lr_steps, lr_gamma=cfg.lr_gamma, warmup_iters=cfg.warmup_iters,
              warmup_factor=cfg.warmup_factor)
    return lambda iteration: lr_factor(iteration, **kw)


# --------------------------------------------------------------------------- --set overrides
def parse_set(items: Sequence[str] | None) -> dict[str, Any]:
    """``["lr=0.01", "model_options.box_head_width=512"]`` -> ``{key: value}`` (YAML values).

    >>> parse_set(["lr=0.01", "gate=film", "attention=false"])
    {'lr': 0.01, 'gate': 'film', 'attention': False}
    """
    import yaml

    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, text = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"--set {item!r}: expected KEY=VALUE (e.g. lr=0.01 or "
                             "model_options.box_head_width=512)")
        try:
            out[key] = yaml.safe_load(text) if text.strip() else None
        except yaml.YAMLError:
            raise InputError(f"--set {item!r}: the value is not a number, word or YAML list") \
                from None
    return out


def check_value_type(key: str, value: Any, default: Any) -> None:
    """An :class:`InputError` when ``value`` (from ``--set key=value``) is not of the type of
    the setting's ``default`` (``None`` defaults accept anything; ints pass for floats).

    >>> check_value_type("lr", 1, 0.002)
    >>> check_value_type("epochs", "ten", 500)
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: --set epochs='ten': expected an integer (like 500)
    """
    if default is None or value is None:
        return
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a word",
             list: "a list", tuple: "a list", dict: "a mapping"}
    want = type(default)
    ok = isinstance(value, want) and not (want is int and isinstance(value, bool))
    if want is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if want in (list, tuple):
        ok = isinstance(value, (list, tuple))
    if not ok:
        raise InputError(f"--set {key}={value!r}: expected {names.get(want, want.__name__)} "
                         f"(like {default!r})")


def apply_config_overrides(fields: Mapping[str, Any], overrides: Mapping[str, Any],
                           allowed: set[str] | None = None) -> dict[str, Any]:
    """``fields`` (TrainConfig keywords) with ``--set`` overrides applied: ``key=value`` sets a
    field, ``model_options.NAME=value`` a model knob (:class:`detector.model.ModelConfig`),
    ``augment_options.NAME=value`` an augmentation option
    (:class:`detector.data.recipe.AugmentOptions`).

    >>> apply_config_overrides({"lr": 0.1}, {"lr": 0.2, "model_options.fpn_channels": 128})
    {'lr': 0.2, 'model_options': {'fpn_channels': 128}}
    >>> apply_config_overrides({}, {"augment_options.jitter_scale_min": 0.5})
    {'augment_options': {'jitter_scale_min': 0.5}}
    """
    from ..data.recipe import AugmentOptions
    from ..model import ModelConfig

    defaults = {f.name: f.default for f in dataclasses.fields(TrainConfig)}
    sub_keys = {"model_options": {f.name: f.default for f in dataclasses.fields(ModelConfig)
                                  if f.init},
                "augment_options": {f.name: f.default
                                    for f in dataclasses.fields(AugmentOptions)}}
    allowed = set(defaults) - {"out"} if allowed is None else allowed
    out = dict(fields)
    for key, value in overrides.items():
        top, _, sub = key.partition(".")
        if top not in allowed:
            raise InputError(f"--set {key}: unknown setting {top!r}; settings: "
                             f"{', '.join(sorted(allowed))} (model knobs as model_options.NAME, "
                             "augmentation options as augment_options.NAME)")
        if sub:
            if top not in sub_keys:
                raise InputError(f"--set {key}: only model_options.NAME and "
                                 "augment_options.NAME take a sub-key")
            knobs = sub_keys[top]
            if sub not in knobs:
                raise InputError(f"--set {key}: {sub!r} is not one of the {top}.NAME "
                                 f"settings: {', '.join(sorted(knobs))}")
            check_value_type(key, value, knobs[sub])
            out[top] = {**(out.get(top) or {}), sub: value}
        else:
            check_value_type(key, value, defaults[top]
                             if defaults[top] is not dataclasses.MISSING else None)
            out[top] = value
    return out


__all__ = ["TrainConfig", "METRIC_KEYS", "RESUMABLE_OVERRIDES", "resume_config", "lr_factor",
           "schedule_of", "parse_set", "check_value_type", "apply_config_overrides"]
