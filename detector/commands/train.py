"""``detector train --data SPEC... --model rgb|raw|raw-cam --out runs/NAME``: train a detector."""

from __future__ import annotations

import argparse
import sys

from ..device import add_device_argument
from ..errors import InputError

#: argparse dest -> ModelConfig knob (collected into TrainConfig.model_options).
MODEL_OPTION_ARGS = {
    "box_batch_size": "box_batch_size_per_image",
    "box_head_width": "box_head_width",
    "rpn_batch_size": "rpn_batch_size_per_image",
    "norm": "norm",
    "trainable_layers": "trainable_layers",
    "stem": "stem",
    "fpn_channels": "fpn_channels",
    "input_transform": "input_transform",
    "anchor_sizes": "anchor_sizes",
}
#: argparse dest -> augmentation option (collected into TrainConfig.augment_options;
#: detector.data.recipe.AugmentOptions). Help texts say what each means and its default.
AUGMENT_OPTION_ARGS = {
    "min_visible_fraction": "boxes with less of their area left in view (cut by the frame "
                            "or covered by a pasted object) become ignore regions (default 0.3)",
    "jitter_scale_min": "jitter: smallest resize factor of the image sides (default 0.3)",
    "jitter_scale_max": "jitter: largest resize factor of the image sides (default 2.0)",
    "paste_probability": "paste: share of images that receive objects (default 0.5)",
    "paste_object_probability": "paste: probability of each object of the other image "
                                "(default 0.5; at least one is pasted)",
    "paste_max_shift_fraction": "paste: largest shift of the pasted objects as a fraction of "
                                "the frame's sides (default 0.25)",
    "reexpose_probability": "reexpose: share of images re-exposed (default 0.5)",
    "reexpose_max_darken_stops": "reexpose: largest shortening of the exposure time, in stops "
                                 "(default 2)",
    "reexpose_max_iso_stops": "reexpose: largest ISO increase, in stops (default 2)",
    "reexpose_max_iso": "reexpose: never raise the ISO above this (default: no limit)",
}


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


def _augment(text: str) -> str:
    from ..data.recipe import parse_augment

    try:
        return parse_augment(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _finite_float(text: str) -> float:
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train",
        help="train a Faster R-CNN (rgb, raw, or raw-cam with camera parameters)",
        description=(
            "Train torchvision's Faster R-CNN on canonical datasets: 'rgb' on the sRGB "
            "renditions, 'raw' on the Bayer mosaic, 'raw-cam' on the mosaic plus ISO, exposure "
            "time, F-number and focal length (the paper's camera branch). SGD with momentum and "
            "weight decay, linear warm-up, step or cosine decay; defaults are the paper's "
            "(batch 4, lr 0.002, 500 epochs). Writes config.yaml, camera_stats.json, "
            "metrics.csv, TensorBoard logs (tb/), last.pt every epoch and best.pt to --out. "
            "--resume continues a stopped run to the same final weights."),
    )
    p.add_argument("--data", nargs="+", metavar="SPEC", default=None,
                   help="training data: [KIND:]PATH[#SPLIT][@WEIGHT] ... (weights mix datasets)")
    p.add_argument("--val", nargs="+", metavar="SPEC", default=None,
                   help="validation data evaluated after each epoch (mAP in metrics.csv; "
                        "best.pt is the best val mAP@0.5)")
    p.add_argument("--model", choices=("rgb", "raw", "raw-cam"), default=None,
                   help="model kind (default raw-cam)")
    p.add_argument("--representation", choices=("rgb", "mosaic", "packed"), default=None,
                   help="input: rgb for --model rgb; mosaic (1 channel, default) or packed "
                        "(4 channels) for raw kinds")
    p.add_argument("--out", required=True, metavar="DIR", help="run folder, e.g. runs/NAME")
    p.add_argument("--epochs", type=_positive_int, default=None, help="epochs (default 500)")
    p.add_argument("--batch", type=_positive_int, default=None, help="images per step (default 4)")
    p.add_argument("--lr", type=float, default=None, help="base learning rate (default 0.002)")
    p.add_argument("--momentum", type=float, default=None, help="SGD momentum (default 0.9)")
    p.add_argument("--weight-decay", type=float, default=None, help="default 1e-4")
    p.add_argument("--schedule", choices=("step", "cosine"), default=None,
                   help="lr decay after warm-up (default step)")
    p.add_argument("--lr-steps", type=_int_list, default=None, metavar="E1,E2",
                   help="step schedule: epochs at which the lr is multiplied by 0.1 "
                        "(default 2/3 and 8/9 of --epochs)")
    p.add_argument("--warmup-iters", type=int, default=None,
                   help="linear warm-up steps (default min(500, one epoch))")
    p.add_argument("--grad-clip", type=float, default=None, metavar="NORM",
                   help="clip the gradient norm to this (default: no clipping)")
    p.add_argument("--backbone", choices=("resnet50", "resnet18", "mobilenet_v3"), default=None,
                   help="image branch (default resnet50, the paper's)")
    p.add_argument("--backbone-weights", default=None, metavar="FILE",
                   help="local state dict for the backbone (e.g. torchvision's resnet50 "
                        "ImageNet file); default random init")
    p.add_argument("--gate", choices=("multiply", "film"), default=None,
                   help="raw-cam fusion: multiply (the paper's) or film (scale and shift)")
    p.add_argument("--no-attention", dest="attention", action="store_const", const=False,
                   default=None, help="raw-cam: drop the camera branch's self-attention")
    p.add_argument("--augment", type=_augment, default=None, metavar="LEVERS",
                   help="training augmentation: none, or a comma-separated set of paste "
                        "(copy-paste of masked objects in linear raw), reexpose (a darker or "
                        "higher-ISO capture with the missing sensor noise), jitter (large-scale "
                        "jitter, Bayer phase kept), flip (phase-preserving h-flip); applied in "
                        "that order (default flip)")
    for dest, text in AUGMENT_OPTION_ARGS.items():
        p.add_argument("--" + dest.replace("_", "-"), dest=dest, type=_finite_float,
                       default=None, help=text)
    p.add_argument("--ema-decay", type=_finite_float, default=None, metavar="D",
                   help="keep an exponential moving average of the weights with this decay "
                        "per step (e.g. 0.998), evaluated beside the raw weights (metrics.csv "
                        "val_ema_*) and saved as ema.pt and best-ema.pt (default: off)")
    p.add_argument("--ema-warmup-steps", type=int, default=None, metavar="N",
                   help="EMA warm-up: the decay of update n is D (1 - exp(-n / N)) "
                        "(default 300)")
    p.add_argument("--train-difficult", dest="train_difficult", action="store_const",
                   const=True, default=None,
                   help="train on boxes marked difficult as ordinary boxes (default: ignore "
                        "regions, neither positive nor negative, as evaluation ignores them)")
    p.add_argument("--camera-lr-factor", type=float, default=None, metavar="F",
                   help="raw-cam: the camera branch's lr as a multiple of --lr (default 10; "
                        "its gate gets no weight decay)")
    p.add_argument("--input-transform", choices=("linear", "sqrt"), default=None,
                   help="raw kinds: pointwise transform of the normalised raw value before "
                        "the network (default linear; sqrt: variance-stabilising)")
    p.add_argument("--fpn-channels", type=_positive_int, default=None,
                   help="width of the FPN levels and RPN head (default 256; 128 is a CPU-scale "
                        "choice)")
    p.add_argument("--anchor-sizes", type=_float_list, default=None, metavar="S0,S1,...",
                   help="one anchor size (px of the model's input) per FPN level (default: "
                        "fitted to the training boxes, see anchors.json in the run folder)")
    p.add_argument("--box-batch-size", type=_positive_int, default=None,
                   help="RoIs sampled per image for the box head (default 512; 64 is a "
                        "CPU-scale choice)")
    p.add_argument("--box-head-width", type=_positive_int, default=None,
                   help="width of the two-layer box head (default 1024)")
    p.add_argument("--rpn-batch-size", type=_positive_int, default=None,
                   help="anchors sampled per image for the RPN loss (default 256)")
    p.add_argument("--norm", choices=("batch", "frozen", "group"), default=None,
                   help="backbone normalisation (default group; frozen with --backbone-weights)")
    p.add_argument("--trainable-layers", type=int, default=None,
                   help="backbone stages trained from the top (default all; 3 with weights); "
                        "raw stems always train")
    p.add_argument("--stem", choices=("direct", "replicate"), default=None,
                   help="mosaic into the stem: direct (1 channel, default) or replicate "
                        "(copied to 3 channels, to reuse RGB weights unchanged)")
    p.add_argument("--fill-policy", choices=("error", "median"), default=None,
                   help="missing camera settings: error (default) or the median of the data")
    p.add_argument("--seed", type=int, default=None, help="seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="data loader workers (default 0)")
    p.add_argument("--val-every", type=_positive_int, default=None,
                   help="validate every N epochs (default 1)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in --out from its last.pt (same settings)")
    p.add_argument("--preset", default=None, metavar="NAME",
                   help="start from an experiment recipe (smoke, cpu-small, paper: see "
                        "'detector experiment table1 --help'); options given here override it")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="torch CPU threads (default: torch's, one per core); use 1 when other "
                        "jobs share the CPU")
    p.add_argument("--amp", action="store_const", const=True, default=None,
                   help="mixed precision: autocast to bfloat16 on the CPU, float16 with a "
                        "gradient scaler (and channels_last) on CUDA")
    p.add_argument("--per-image-sampling", action="store_const", const=True, default=None,
                   help="draw the RPN and RoI loss samples of each image from a seed of (seed, "
                        "epoch, position in the epoch) instead of torch's global RNG: always "
                        "on under torchrun; give it to a one-process run that should match one")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    add_device_argument(p)
    p.set_defaults(func=run, device=None)


def preset_fields(name: str, model: str) -> dict:
    """The TrainConfig fields a named experiment recipe sets for one model kind."""
    from ..experiment.presets import get_preset, kind_train_fields

    fields = kind_train_fields(get_preset(name).resolved_recipe(), model)
    fields.pop("model", None)
    return fields


def config_from_args(args: argparse.Namespace):
    """(TrainConfig, names of the settings given on the command line)."""
    from ..engine.train import TrainConfig

    given: set[str] = set()
    kw = {}
    for name in ("data", "val", "model", "representation", "epochs", "batch", "lr", "momentum",
                 "weight_decay", "schedule", "lr_steps", "warmup_iters", "grad_clip", "backbone",
                 "backbone_weights", "gate", "attention", "augment", "train_difficult",
                 "camera_lr_factor",
                 "fill_policy", "seed",
                 "workers", "device", "val_every", "amp", "per_image_sampling",
                 "ema_decay", "ema_warmup_steps"):
        v = getattr(args, name, None)
        if v is not None:
            kw[name] = v
            given.add(name)
    options = {MODEL_OPTION_ARGS[a]: getattr(args, a) for a in MODEL_OPTION_ARGS
               if getattr(args, a, None) is not None}
    augment_options = {a: getattr(args, a) for a in AUGMENT_OPTION_ARGS
                       if getattr(args, a, None) is not None}
    if getattr(args, "preset", None):
        base = preset_fields(args.preset, kw.get("model", "raw-cam"))
        options = {**base.pop("model_options", {}), **options}
        augment_options = {**base.pop("augment_options", {}), **augment_options}
        kw = {**base, **kw}
        given |= set(base)
    if options:
        kw["model_options"] = options
        given.add("model_options")
    if augment_options:
        kw["augment_options"] = augment_options
        given.add("augment_options")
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
