"""Training recipes shared by the experiments: ``smoke``, ``cpu-small`` and ``paper``.

A recipe is the part of a :class:`detector.engine.config.TrainConfig` that an experiment
holds fixed across its runs (epochs, batch, lr, schedule, backbone, model knobs, ...) plus:

- ``raw_representation``: what ``raw`` and ``raw-cam`` read (``mosaic``: the paper's
  1-channel H x W mosaic; ``packed``: 4 x H/2 x W/2 RGGB planes); ``rgb`` always reads
  the sRGB renditions.
- ``rgb_model_options``: model knobs for ``rgb`` only (e.g. ``min_size``/``max_size`` so
  that rgb sees the packed planes' spatial resolution).
- ``raw_model_options``: model knobs for the raw kinds only (``raw``, ``raw-cam``; e.g.
  ``input_level_percentile``, which an rgb model refuses).
- ``eval_batch``: images per forward pass at evaluation.

The experiment records the resolved recipe in ``experiment.yaml``; ``--from DIR`` uses that
record, not this file, so a later change of a preset never changes an old experiment.

``cpu-small`` sizing, measured on the development machine (2 CPU cores, two training runs
side by side with ``--threads 1`` each, 2026-12-16; ``results/learning-curve/``): on the
benchmark's 640 training images (300 x 200, packed to 4 x 100 x 150; rgb resized to
100 x 150) a step of 4 images takes about 1.30 s of wall time (0.33 s per image), one
epoch 160 steps, about 3.7 min; evaluating the 160 test images takes about 31 s. The
learning curves of raw and rgb were still rising at 12 epochs (1920 steps, 41 min), the
budget of about 40 minutes per model that sets :data:`CPU_SMALL_EPOCHS`. Table I with this
preset: 9 runs x (12 x 3.7 min + 0.5 min) = about 7.5 h of one core, 3.8 h with two
``detector experiment table1 ... --threads 1`` processes sharing the experiment.
``benchmarks/bench_model.py --only step-cost`` measures a step against the backbone's.

``cpu-small``'s augmentation is copy-paste of masked objects (on half the images) and the
phase-preserving flip. Of the levers measured alone on the benchmark (issue 21,
``results/generalisation/``, raw, 1920 steps), copy-paste was the one that raised the
unseen-scene numbers in seed 0 (mAP@0.5 0.319 -> 0.343, mAP@[.5:.95] 0.120 -> 0.151, the
AR0132 capture of the test scenes 0.291 -> 0.332) and cut the train/test gap (0.539 ->
0.431); over seeds 0-2 its mAP@0.5 is 0.322 +- 0.019 (flip alone in Table I: 0.312 +-
0.006, inside the spread), its gap 0.444 +- 0.012 and every seed gains at mAP@0.75 and
@[.5:.95];
large-scale jitter ends the memorising but underfits at this budget, and re-exposure moved
the test number by less than the seed spread. The raw kinds also divide each image by its
own 99th-percentile level (``raw_model_options.input_level_percentile``, lever 6): over
seeds 0-2 it raised the unseen-scene mAP@0.5 of copy-paste + flip in every seed (+0.032,
+0.030, +0.010; 0.347 +- 0.030) and the AR0132 capture of the test scenes in every seed
(+0.026, +0.033, +0.019), with the train/test gap unchanged (0.440). Datasets without instance masks (format
version 1, PASCAL RAW) train with the flip alone, and the run says so. Table I's committed
results were made with the flip-only recipe (their ``experiment.yaml`` records it).

``cpu-small-levers`` is ``cpu-small`` with the levers of issue 21 on (copy-paste,
re-exposure, large-scale jitter, flip: :mod:`detector.data.recipe`; weight averaging with
decay 0.998: :mod:`detector.engine.ema`; not the channel gains of lever 6), at the
levers' default options. It names the
recipe to measure, not a measured result: the levers alone and together are compared with
``cpu-small`` in ``results/generalisation/``.

>>> get_preset("cpu-small").recipe["backbone"], get_preset("cpu-small").recipe["augment"]
('resnet18', 'paste,flip')
>>> sorted(PRESETS)
['cpu-small', 'cpu-small-levers', 'paper', 'smoke']
>>> get_preset("cpu-small-levers").recipe["augment"]
'paste,reexpose,jitter,flip'
>>> get_preset("gpu")
Traceback (most recent call last):
...
rawsight_format.errors.InputError: unknown preset 'gpu'; presets: cpu-small, cpu-small-levers, paper, smoke
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import InputError
from ..model.kinds import kind_spec

#: TrainConfig fields an experiment sets per run (never part of a recipe or of ``--set``).
PER_RUN_FIELDS = ("data", "out", "model", "representation", "seed", "val", "resume")
#: TrainConfig fields that change how a run executes but not its result.
RUNTIME_FIELDS = ("workers", "device", "progress")
#: Recipe keys that are not TrainConfig fields.
RECIPE_EXTRA_KEYS = ("raw_representation", "rgb_model_options", "raw_model_options",
                     "eval_batch")

CPU_SMALL_EPOCHS = 12


@dataclass(frozen=True)
class Preset:
    """A named recipe (see the module docstring) and what it is for."""

    name: str
    description: str
    recipe: Mapping[str, Any]
    data_size: tuple[int, int] | None = None      # (width, height) it was sized for
    notes: str = ""

    def resolved_recipe(self) -> dict[str, Any]:
        """A deep copy of the recipe (safe to modify)."""
        return copy.deepcopy(dict(self.recipe))


PRESETS: dict[str, Preset] = {
    "smoke": Preset(
        name="smoke",
        description="tests only: one epoch of a tiny MobileNet-v3 detector (seconds per run)",
        recipe={
            "epochs": 1, "batch": 2, "lr": 0.005, "schedule": "step", "warmup_iters": 1,
            "backbone": "mobilenet_v3", "augment": "flip", "grad_clip": 10.0,
            "model_options": {"box_batch_size_per_image": 16, "box_head_width": 32,
                              "rpn_batch_size_per_image": 32,
                              "rpn_pre_nms_top_n_train": 200, "rpn_post_nms_top_n_train": 100,
                              "rpn_pre_nms_top_n_test": 100, "rpn_post_nms_top_n_test": 50},
            "raw_representation": "mosaic", "rgb_model_options": {}, "eval_batch": 2,
        },
        data_size=(64, 48)),
    "cpu-small": Preset(
        name="cpu-small",
        description=("2-core CPU: ResNet-18 + a 128-wide FPN; raw kinds read the packed "
                     "4 x 100 x 150 RGGB planes of the 300 x 200 benchmark under a "
                     "variance-stabilising sqrt, rgb its sRGB rendition resized to the same "
                     "100 x 150; anchors fitted to the training "
                     "boxes; 64 RoIs per image, 256-wide box head, 600/300 proposals; batch 4, "
                     f"lr 0.02, 300 warm-up steps, cosine decay, {CPU_SMALL_EPOCHS} epochs; "
                     "copy-paste of masked objects (half the images) and flip; raw kinds "
                     "divide each image by its 99th-percentile level"),
        recipe={
            "epochs": CPU_SMALL_EPOCHS, "batch": 4, "lr": 0.02, "schedule": "cosine",
            "warmup_iters": 300, "backbone": "resnet18", "augment": "paste,flip",
            "grad_clip": 10.0,
            "model_options": {"box_batch_size_per_image": 64, "box_head_width": 256,
                              "fpn_channels": 128, "input_transform": "sqrt",
                              "rpn_pre_nms_top_n_train": 600, "rpn_post_nms_top_n_train": 300,
                              "rpn_pre_nms_top_n_test": 600, "rpn_post_nms_top_n_test": 300},
            "raw_representation": "packed",
            "rgb_model_options": {"min_size": 100, "max_size": 150,
                                  "input_transform": "linear"},
            "raw_model_options": {"input_level_percentile": 99.0}, "eval_batch": 4,
        },
        data_size=(300, 200),
        notes="datasets/bench#train (640 images of 300 x 200: 160 scenes x 4 captures), "
              "tested on #test (160: 40 scenes x 4)"),
    "paper": Preset(
        name="paper",
        description=("the paper's recipe, for a GPU: ResNet-50 + FPN on the 400 x 600 mosaic, "
                     "batch 4, SGD lr 0.002, 500 epochs (step decay at 2/3 and 8/9)"),
        recipe={
            "epochs": 500, "batch": 4, "lr": 0.002, "schedule": "step",
            "backbone": "resnet50", "augment": "flip",
            "model_options": {},
            "raw_representation": "mosaic", "rgb_model_options": {}, "eval_batch": 4,
        },
        data_size=(600, 400),
        notes="PASCAL RAW (detector prepare pascalraw) or datasets/bench (600 x 400)"),
}


def variant(base: Preset, name: str, description: str, **changes: Any) -> Preset:
    """``base`` with some recipe keys changed (``changes``), under another name."""
    recipe = copy.deepcopy(dict(base.recipe))
    recipe.update(copy.deepcopy(changes))
    return Preset(name=name, description=description, recipe=recipe, data_size=base.data_size,
                  notes=base.notes)


PRESETS["cpu-small-levers"] = variant(
    PRESETS["cpu-small"], "cpu-small-levers",
    "cpu-small with issue 21's levers: copy-paste from instance masks and re-exposure in raw "
    "(each on half the images), large-scale jitter 0.3-2.0, flip, and an EMA of the weights "
    "(decay 0.998, evaluated and saved beside them)",
    augment="paste,reexpose,jitter,flip", augment_options={}, ema_decay=0.998)


def get_preset(name: str) -> Preset:
    """The preset called ``name`` (a clear :class:`InputError` for an unknown one)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise InputError(f"unknown preset {name!r}; presets: {', '.join(sorted(PRESETS))}") \
            from None


def kind_train_fields(recipe: Mapping[str, Any], kind: str) -> dict[str, Any]:
    """The TrainConfig fields of one model kind under ``recipe`` (no data/out/seed).

    >>> r = get_preset("cpu-small").recipe
    >>> kind_train_fields(r, "raw")["representation"], kind_train_fields(r, "rgb")["representation"]
    ('packed', 'rgb')
    >>> [kind_train_fields(r, k)["model_options"].get("input_level_percentile")
    ...  for k in ("raw", "raw-cam", "rgb")]
    [99.0, 99.0, None]
    """
    fields = {k: copy.deepcopy(v) for k, v in recipe.items() if k not in RECIPE_EXTRA_KEYS}
    options = dict(fields.get("model_options") or {})
    spec = kind_spec(kind)
    if spec.raw_input:
        options.update(recipe.get("raw_model_options") or {})
        fields["representation"] = recipe.get("raw_representation", spec.default_representation)
    else:
        options.update(recipe.get("rgb_model_options") or {})
        fields["representation"] = spec.default_representation
    fields["model_options"] = options
    fields["model"] = kind
    return fields


__all__ = ["Preset", "PRESETS", "get_preset", "variant", "kind_train_fields", "PER_RUN_FIELDS",
           "RUNTIME_FIELDS", "RECIPE_EXTRA_KEYS", "CPU_SMALL_EPOCHS"]
