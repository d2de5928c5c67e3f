"""``detector train --data SPEC... --model KIND --out runs/NAME``: train a detector.

Every option is declared once, in :data:`TRAIN_OPTIONS`: its flag, the setting it fills
(a :class:`~detector.engine.config.TrainConfig` field, ``model_options.NAME``, a
:class:`~detector.model.ModelConfig` knob, or ``augment_options.NAME``, a
:class:`~detector.data.recipe.AugmentOptions` field) and its argparse keywords. A setting
is taken from, in order of precedence: its flag or ``--set KEY=VALUE`` (both for one setting is an
error), the ``--preset`` recipe, the TrainConfig default.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any, NamedTuple

from ..device import DEVICE_CHOICES
from ..errors import InputError
from ..model.kinds import ALL_REPRESENTATIONS, DEFAULT_KIND, KINDS, MODEL_KINDS, kinds_phrase


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v} is not a positive integer")
    return v


def _int_list(text: str) -> list[int]:
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated epochs") from None


def _float_list(text: str) -> list[list[float]]:
    try:
        sizes = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated sizes") from None
    if not sizes or min(sizes) <= 0:
        raise argparse.ArgumentTypeError(f"{text!r}: anchor sizes must be positive")
    return [[v] for v in sizes]


def _finite_float(text: str) -> float:
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def _augment(text: str) -> str:
    from ..data.recipe import parse_augment

    try:
        return parse_augment(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


class TrainOption(NamedTuple):
    """One ``detector train`` option: ``flag``, the setting it fills (``target``: a TrainConfig
    field, ``model_options.NAME`` or ``augment_options.NAME``; ``None``: a command option,
    its value under ``dest``)
    and its argparse keywords (``default`` is ``None`` unless given: not set)."""

    flag: str
    target: str | None
    kwargs: dict[str, Any]
    dest: str | None = None


def _opt(flag: str, target: str | None, **kwargs) -> TrainOption:
    dest = kwargs.pop("dest", None) or target or flag.lstrip("-").replace("-", "_")
    return TrainOption(flag, target, kwargs, dest)


KIND_CHOICES = tuple(MODEL_KINDS)


def _representations_help() -> str:
    """``rgb for --model rgb; mosaic (default) or packed for --model raw, raw-cam``."""
    by_inputs: dict[tuple[str, ...], list[str]] = {}
    for spec in KINDS.values():
        by_inputs.setdefault(spec.representations, []).append(spec.name)
    return "; ".join(
        " or ".join(r + (" (default)" if i == 0 and len(reps) > 1 else "")
                    for i, r in enumerate(reps)) + f" for --model {', '.join(kinds)}"
        for reps, kinds in by_inputs.items())

#: Every option of ``detector train``, in ``--help`` order.
TRAIN_OPTIONS: tuple[TrainOption, ...] = (
    _opt("--data", "data", nargs="+", metavar="SPEC",
         help="training data: [KIND:]PATH[#SPLIT][@WEIGHT] ... (weights mix datasets)"),
    _opt("--val", "val", nargs="+", metavar="SPEC",
         help="validation data evaluated after each epoch (mAP in metrics.csv; best.pt is the "
              "best val mAP@0.5)"),
    _opt("--model", "model", choices=KIND_CHOICES, help=f"model kind (default {DEFAULT_KIND})"),
    _opt("--representation", "representation", choices=ALL_REPRESENTATIONS,
         help=f"input: {_representations_help()}"),
    _opt("--out", None, required=True, metavar="DIR", help="run folder, e.g. runs/NAME"),
    _opt("--epochs", "epochs", type=_positive_int, help="epochs (default 500)"),
    _opt("--batch", "batch", type=_positive_int, help="images per step (default 4)"),
    _opt("--lr", "lr", type=float, help="base learning rate (default 0.002)"),
    _opt("--momentum", "momentum", type=float, help="SGD momentum (default 0.9)"),
    _opt("--weight-decay", "weight_decay", type=float, help="default 1e-4"),
    _opt("--schedule", "schedule", choices=("step", "cosine"),
         help="lr decay after warm-up (default step)"),
    _opt("--lr-steps", "lr_steps", type=_int_list, metavar="E1,E2",
         help="step schedule: epochs at which the lr is multiplied by 0.1 (default 2/3 and "
              "8/9 of --epochs)"),
    _opt("--warmup-iters", "warmup_iters", type=int,
         help="linear warm-up steps (default min(500, one epoch))"),
    _opt("--grad-clip", "grad_clip", type=float, metavar="NORM",
         help="clip the gradient norm to this (default: no clipping)"),
    _opt("--backbone", "backbone", choices=("resnet50", "resnet18", "mobilenet_v3"),
         help="image branch (default resnet50, the paper's)"),
    _opt("--backbone-weights", "backbone_weights", metavar="FILE",
         help="local state dict for the backbone (e.g. torchvision's resnet50 ImageNet file); "
              "default random init"),
    _opt("--gate", "gate", choices=("multiply", "film"),
         help="raw-cam fusion: multiply (the paper's) or film (scale and shift)"),
    _opt("--no-attention", "attention", action="store_const", const=False,
         help="raw-cam: drop the camera branch's self-attention"),
    _opt("--augment", "augment", type=_augment, metavar="LEVERS",
         help="training augmentation: none, or a comma-separated set of paste (copy-paste of "
              "masked objects in linear raw), reexpose (a darker or higher-ISO capture with "
              "the missing sensor noise), gain (per-channel gains on the red and blue sites, "
              "within real cameras' colour responses), jitter (large-scale jitter, Bayer "
              "phase kept), flip (phase-preserving h-flip); applied in that order (default "
              "flip)"),
    _opt("--min-visible-fraction", "augment_options.min_visible_fraction", type=_finite_float,
         help="boxes with less of their area left in view (cut by the frame or covered by a "
              "pasted object) become ignore regions (default 0.3)"),
    _opt("--jitter-scale-min", "augment_options.jitter_scale_min", type=_finite_float,
         help="jitter: smallest resize factor of the image sides (default 0.3)"),
    _opt("--jitter-scale-max", "augment_options.jitter_scale_max", type=_finite_float,
         help="jitter: largest resize factor of the image sides (default 2.0)"),
    _opt("--paste-probability", "augment_options.paste_probability", type=_finite_float,
         help="paste: share of images that receive objects (default 0.5)"),
    _opt("--paste-object-probability", "augment_options.paste_object_probability",
         type=_finite_float,
         help="paste: probability of each object of the other image (default 0.5; at least "
              "one is pasted)"),
    _opt("--paste-max-shift-fraction", "augment_options.paste_max_shift_fraction",
         type=_finite_float,
         help="paste: largest shift of the pasted objects as a fraction of the frame's sides "
              "(default 0.25)"),
    _opt("--reexpose-probability", "augment_options.reexpose_probability", type=_finite_float,
         help="reexpose: share of images re-exposed (default 0.5)"),
    _opt("--reexpose-max-darken-stops", "augment_options.reexpose_max_darken_stops",
         type=_finite_float,
         help="reexpose: largest shortening of the exposure time, in stops (default 2)"),
    _opt("--reexpose-max-iso-stops", "augment_options.reexpose_max_iso_stops",
         type=_finite_float, help="reexpose: largest ISO increase, in stops (default 2)"),
    _opt("--reexpose-max-iso", "augment_options.reexpose_max_iso", type=_finite_float,
         help="reexpose: never raise the ISO above this (default: no limit)"),
    _opt("--gain-probability", "augment_options.gain_probability", type=_finite_float,
         help="gain: share of images whose red and blue sites get gains (default 0.5)"),
    _opt("--gain-red-min", "augment_options.gain_red_min", type=_finite_float,
         help="gain: smallest red-site gain (default 0.84; log-uniform; the spread of real "
              "cameras' R/G around the D3200's, detector/data/gain.py)"),
    _opt("--gain-red-max", "augment_options.gain_red_max", type=_finite_float,
         help="gain: largest red-site gain (default 1.19)"),
    _opt("--gain-blue-min", "augment_options.gain_blue_min", type=_finite_float,
         help="gain: smallest blue-site gain (default 0.68)"),
    _opt("--gain-blue-max", "augment_options.gain_blue_max", type=_finite_float,
         help="gain: largest blue-site gain (default 1.46)"),
    _opt("--ema-decay", "ema_decay", type=_finite_float, metavar="D",
         help="keep an exponential moving average of the weights with this decay per step "
              "(e.g. 0.998), evaluated beside the raw weights (metrics.csv val_ema_*) and "
              "saved as ema.pt and best-ema.pt (default: off)"),
    _opt("--ema-warmup-steps", "ema_warmup_steps", type=int, metavar="N",
         help="EMA warm-up: the decay of update n is D (1 - exp(-n / N)) (default 300)"),
    _opt("--train-difficult", "train_difficult", action="store_const", const=True,
         help="train on boxes marked difficult as ordinary boxes (default: ignore regions, "
              "neither positive nor negative, as evaluation ignores them)"),
    _opt("--camera-lr-factor", "camera_lr_factor", type=float, metavar="F",
         help="raw-cam: the camera branch's lr as a multiple of --lr (default 10; its gate "
              "gets no weight decay)"),
    _opt("--input-transform", "model_options.input_transform", choices=("linear", "sqrt"),
         help="raw kinds: pointwise transform of the normalised raw value before the network "
              "(default linear; sqrt: variance-stabilising)"),
    _opt("--input-level-percentile", "model_options.input_level_percentile",
         type=_finite_float, metavar="P",
         help="raw kinds: divide each image by the P-th percentile of its normalised raw "
              "values (per image, all sites together; clipped at 4x that level), before "
              "--input-transform; saved in the checkpoint, so evaluate, predict and the ONNX "
              "export apply it too (default: off; e.g. 99)"),
    _opt("--fpn-channels", "model_options.fpn_channels", type=_positive_int,
         help="width of the FPN levels and RPN head (default 256; 128 is a CPU-scale choice)"),
    _opt("--anchor-sizes", "model_options.anchor_sizes", type=_float_list, metavar="S0,S1,...",
         help="one anchor size (px of the model's input) per FPN level (default: fitted to the "
              "training boxes, see anchors.json in the run folder)"),
    _opt("--box-batch-size", "model_options.box_batch_size_per_image", type=_positive_int,
         help="RoIs sampled per image for the box head (default 512; 64 is a CPU-scale "
              "choice)"),
    _opt("--box-head-width", "model_options.box_head_width", type=_positive_int,
         help="width of the two-layer box head (default 1024)"),
    _opt("--rpn-batch-size", "model_options.rpn_batch_size_per_image", type=_positive_int,
         help="anchors sampled per image for the RPN loss (default 256)"),
    _opt("--norm", "model_options.norm", choices=("batch", "frozen", "group"),
         help="backbone normalisation (default group; frozen with --backbone-weights)"),
    _opt("--trainable-layers", "model_options.trainable_layers", type=int,
         help="backbone stages trained from the top (default all; 3 with weights); raw stems "
              "always train"),
    _opt("--stem", "model_options.stem", choices=("direct", "replicate"),
         help="mosaic into the stem: direct (1 channel, default) or replicate (copied to 3 "
              "channels, to reuse RGB weights unchanged)"),
    _opt("--fill-policy", "fill_policy", choices=("error", "median"),
         help="missing camera settings: error (default) or the median of the data"),
    _opt("--seed", "seed", type=int, help="seed (default 0)"),
    _opt("--workers", "workers", type=int, help="data loader workers (default 0)"),
    _opt("--val-every", "val_every", type=_positive_int,
         help="validate every N epochs (default 1)"),
    _opt("--resume", None, action="store_true",
         help="continue the run in --out from its last.pt (same settings)"),
    _opt("--preset", None, metavar="NAME",
         help="start from an experiment recipe (smoke, cpu-small, cpu-small-levers, paper: "
              "see 'detector experiment table1 --help'); options given here override it"),
    _opt("--set", None, dest="overrides", action="append", metavar="KEY=VALUE",
         help="set any training setting, e.g. --set lr=0.005 --set "
              "model_options.fpn_channels=128 --set augment_options.jitter_scale_min=0.5 "
              "(repeatable; a setting's own flag and --set may not both give it)"),
    _opt("--threads", None, type=_positive_int,
         help="torch CPU threads (default: torch's, one per core); use 1 when other jobs "
              "share the CPU"),
    _opt("--amp", "amp", action="store_const", const=True,
         help="mixed precision: autocast to bfloat16 on the CPU, float16 with a gradient "
              "scaler (and channels_last) on CUDA"),
    _opt("--per-image-sampling", "per_image_sampling", action="store_const", const=True,
         help="draw the RPN and RoI loss samples of each image from a seed of (seed, epoch, "
              "position in the epoch) instead of torch's global RNG: always on under "
              "torchrun; give it to a one-process run that should match one"),
    _opt("--quiet", None, action="store_true", help="no progress bars"),
    _opt("--device", "device", metavar="|".join(DEVICE_CHOICES),
         help="where to run (auto: CUDA when present, else CPU; default auto)"),
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train",
        help=f"train a Faster R-CNN ({kinds_phrase()}; see --model)",
        description=(
            "Train torchvision's Faster R-CNN on canonical datasets: "
            + ", ".join(k.summary for k in KINDS.values()) + ". SGD with momentum and "
            "weight decay, linear warm-up, step or cosine decay; defaults are the paper's "
            "(batch 4, lr 0.002, 500 epochs). Writes config.yaml, camera_stats.json, "
            "metrics.csv, TensorBoard logs (tb/), last.pt every epoch and best.pt to --out. "
            "--resume continues a stopped run to the same final weights."),
    )
    for opt in TRAIN_OPTIONS:
        kwargs = dict(opt.kwargs)
        if kwargs.get("action") not in ("store_true",):
            kwargs.setdefault("default", None)
        if "action" not in kwargs and "choices" not in kwargs:  # argparse's own, not the dest's
            kwargs.setdefault("metavar", opt.flag.lstrip("-").replace("-", "_").upper())
        p.add_argument(opt.flag, dest=opt.dest, **kwargs)
    p.set_defaults(func=run)


def preset_fields(name: str, model: str) -> dict:
    """The TrainConfig fields a named experiment recipe sets for one model kind."""
    from ..experiment.presets import get_preset, kind_train_fields

    fields = kind_train_fields(get_preset(name).resolved_recipe(), model)
    fields.pop("model", None)
    return fields


def given_settings(args: argparse.Namespace) -> dict[str, Any]:
    """``{setting: value}`` of every setting the command line gives, by flag or ``--set``
    (``model_options.NAME`` keys for model knobs, ``augment_options.NAME`` for the levers'
    options)."""
    from ..engine.config import parse_set

    flags = {o.target: getattr(args, o.dest) for o in TRAIN_OPTIONS
             if o.target is not None and getattr(args, o.dest, None) is not None}
    overrides = parse_set(getattr(args, "overrides", None))
    flag_of = {o.target: o.flag for o in TRAIN_OPTIONS if o.target is not None}
    for key in overrides:
        if key in flags:
            raise InputError(f"--set {key} and {flag_of[key]} both set {key}; give it once")
    if "out" in overrides:
        raise InputError("--set out: the run folder is --out")
    return {**flags, **overrides}


def config_from_args(args: argparse.Namespace):
    """(TrainConfig, names of the settings given on the command line or by the preset)."""
    from ..engine.config import TrainConfig, apply_config_overrides

    settings = given_settings(args)
    base: dict[str, Any] = {}
    if getattr(args, "preset", None):
        base = preset_fields(args.preset, settings.get("model", DEFAULT_KIND))
    kw = apply_config_overrides(base, settings)
    given = set(base) | {key.partition(".")[0] for key in settings}
    for key in ("model_options", "augment_options"):
        if key in kw and not kw[key]:
            del kw[key]
            given.discard(key)
    if args.quiet:
        kw["progress"] = False
    if "data" not in kw:
        if not args.resume:
            raise InputError("--data is required (a dataset spec such as datasets/demo#train)")
        kw["data"] = []
    return TrainConfig(out=args.out, **kw), given


def run(args: argparse.Namespace) -> int:
    from ..engine.train import NonFiniteLossError, train

    cfg, given = config_from_args(args)
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    try:
        result = train(cfg, resume=args.resume, given=given)
    except NonFiniteLossError as exc:
        print(f"detector train: {exc}", file=sys.stderr)
        return 1
    best = result.best or {}
    val = ", ".join(f"val {k} {best[f'val_{k}']:.3f}" for k in ("map_50", "map_75", "map")
                    if best.get(f"val_{k}") is not None)
    print(f"detector train: {result.out}: {result.epochs_done} epochs, {result.iterations} steps; "
          f"last {result.last_checkpoint}"
          + (f"; best {result.best_checkpoint} (epoch {best.get('epoch')}"
             f"{', ' + val if val else ''})" if result.best_checkpoint else ""))
    return 0
