"""``detector train``'s options (one table, ``--set``), the kinds table, and the trainer's hook
order: no training, so these run in well under a second."""

from __future__ import annotations

import dataclasses

import pytest

from detector.cli import build_parser
from detector.commands.train import TRAIN_OPTIONS, config_from_args
from detector.data.recipe import AugmentOptions
from detector.engine.config import TrainConfig
from detector.engine.trainer import HookBase, TrainerBase
from detector.errors import InputError
from detector.model import KINDS, MODEL_KINDS, ModelConfig


def config_of(*argv: str):
    return config_from_args(build_parser().parse_args(["train", "--out", "o", *argv]))


def test_set_overrides_fields_and_model_knobs():
    cfg, given = config_of("--data", "d", "--set", "lr=0.01", "--set",
                           "model_options.fpn_channels=128", "--set", "lr_steps=[3, 5]")
    assert (cfg.lr, cfg.lr_steps, cfg.model_options) == (0.01, [3, 5], {"fpn_channels": 128})
    assert given == {"data", "lr", "lr_steps", "model_options"}


def test_flags_and_set_reach_the_same_config():
    by_flags, _ = config_of("--data", "d", "--box-batch-size", "64", "--no-attention",
                            "--epochs", "3", "--model", "raw")
    by_set, _ = config_of("--data", "d", "--set", "model_options.box_batch_size_per_image=64",
                          "--set", "attention=false", "--set", "epochs=3", "--set", "model=raw")
    assert by_flags == by_set
    assert by_flags.model_options == {"box_batch_size_per_image": 64}
    assert by_flags.attention is False and by_flags.model == "raw"


def test_flags_override_the_preset_and_keep_its_model_options():
    cfg, given = config_of("--data", "d", "--preset", "cpu-small", "--fpn-channels", "64",
                           "--epochs", "2")
    assert cfg.epochs == 2 and cfg.model_options["fpn_channels"] == 64
    assert cfg.model_options["box_batch_size_per_image"] == 64  # the preset's, kept
    assert {"epochs", "model_options", "backbone"} <= given
    assert cfg.model_options["input_level_percentile"] == 99.0  # cpu-small's raw level
    rgb, _ = config_of("--data", "d", "--preset", "cpu-small", "--model", "rgb")
    assert "input_level_percentile" not in rgb.model_options  # raw kinds only
    assert rgb.model_options["min_size"] == 100


def test_the_levers_by_flag_by_set_and_by_preset():
    by_flags, given = config_of("--data", "d", "--augment", "flip,jitter", "--jitter-scale-min",
                                "0.5", "--paste-probability", "1", "--ema-decay", "0.99",
                                "--ema-warmup-steps", "7")
    by_set, _ = config_of("--data", "d", "--set", "augment=jitter,flip", "--set",
                          "augment_options.jitter_scale_min=0.5", "--set",
                          "augment_options.paste_probability=1.0", "--set", "ema_decay=0.99",
                          "--set", "ema_warmup_steps=7")
    assert by_flags.augment == "jitter,flip"  # canonical order
    assert by_flags.augment_options == {"jitter_scale_min": 0.5, "paste_probability": 1.0}
    assert (by_flags.ema_decay, by_flags.ema_warmup_steps) == (0.99, 7)
    assert by_flags == by_set and {"augment", "augment_options", "ema_decay"} <= given
    levers, _ = config_of("--data", "d", "--preset", "cpu-small-levers", "--reexpose-max-iso",
                          "3200")
    assert (levers.augment, levers.ema_decay) == ("paste,reexpose,jitter,flip", 0.998)
    assert levers.augment_options == {"reexpose_max_iso": 3200.0}
    assert levers.model_options["box_batch_size_per_image"] == 64  # cpu-small's, kept
    plain, given = config_of("--data", "d")
    assert (plain.augment, plain.augment_options, plain.ema_decay) == ("flip", {}, None)
    assert "augment_options" not in given


@pytest.mark.parametrize("argv, message", [
    (("--augment", "flip,spin"), None),
    (("--set", "augment=flip,spin"), "unknown lever 'spin'"),
    (("--set", "augment_options.jitter_scale_min=3"), "jitter scales must be 0 < min <= max"),
    (("--set", "ema_decay=1.0"), "--ema-decay must be in \\(0, 1\\)"),
    (("--ema-warmup-steps", "-1"), "--ema-warmup-steps must be an integer >= 0"),
])
def test_bad_levers_are_refused(argv, message):
    if message is None:  # argparse's own refusal (exit 2 with the sentence)
        with pytest.raises(SystemExit):
            config_of("--data", "d", *argv)
        return
    cfg, _ = config_of("--data", "d", *argv)
    with pytest.raises(InputError, match=message):
        cfg.resolved()


@pytest.mark.parametrize("argv, message", [
    (("--lr", "0.1", "--set", "lr=0.2"), "--set lr and --lr both set lr"),
    (("--set", "epochs=ten"), "--set epochs='ten': expected an integer"),
    (("--set", "learning_rate=0.1"), "unknown setting 'learning_rate'"),
    (("--set", "model_options.fpn_width=64"), "'fpn_width' is not one of the model_options.NAME"),
    (("--set", "lr.x=1"), "only model_options.NAME and augment_options.NAME take a sub-key"),
    (("--set", "augment_options.jitter_min=0.5"),
     "'jitter_min' is not one of the augment_options.NAME"),
    (("--set", "augment_options.jitter_scale_min=small"),
     "--set augment_options.jitter_scale_min='small': expected a number"),
    (("--set", "out=elsewhere"), "the run folder is --out"),
])
def test_bad_set_is_one_clear_sentence(argv, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace("[", r"\[")):
        config_of("--data", "d", *argv)


def test_every_option_fills_a_real_setting():
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    subs = {"model_options": {f.name for f in dataclasses.fields(ModelConfig) if f.init},
            "augment_options": {f.name for f in dataclasses.fields(AugmentOptions)}}
    for opt in TRAIN_OPTIONS:
        if opt.target is None:
            continue
        top, _, sub = opt.target.partition(".")
        assert top in fields and (not sub or sub in subs.get(top, ())), opt
    # every augmentation option has its flag, declared once
    targets = [o.target for o in TRAIN_OPTIONS if o.target]
    assert {t.partition(".")[2] for t in targets if t.startswith("augment_options.")} \
        == subs["augment_options"]
    assert len(targets) == len(set(targets))


def test_the_cli_offers_the_kinds_of_the_table():
    model = next(o for o in TRAIN_OPTIONS if o.flag == "--model")
    assert tuple(model.kwargs["choices"]) == MODEL_KINDS == tuple(KINDS)
    for name, spec in KINDS.items():
        assert ModelConfig(kind=name).representation == spec.default_representation
        assert TrainConfig(data=["d"], out="o", model=name).resolved().representation == \
            spec.default_representation


class _Optimiser:
    param_groups = [{"lr": 0.5}]


class _Trainer(TrainerBase):
    def epoch_batches(self, epoch):
        return [1.0, 3.0]

    def run_step(self, batch):
        self.step_loss, self.step_values = batch, {"loss_classifier": batch}
        self.call("after_forward")
        self.call("after_backward")
        self.iteration += 1


class _Recorder(HookBase):
    def __init__(self, log, stop_after=None):
        self.log, self.stop_after = log, stop_after

    def __getattribute__(self, name):
        if name in ("before_train", "after_train", "before_epoch", "after_epoch", "before_step",
                    "after_forward", "after_backward", "after_step"):
            def call(trainer):
                self.log.append((name, trainer.epoch, trainer.step))
                if name == "after_backward":
                    trainer.step_metrics["camera"] = {"gate_mean": 2.0 * trainer.step_loss}
                if name == "after_epoch" and trainer.epoch + 1 == self.stop_after:
                    trainer.stop = True
            return call
        return object.__getattribute__(self, name)

    def state_dict(self):
        return {"recorder": len(self.log)}


def test_the_trainer_calls_hooks_in_order_averages_and_stops():
    log = []
    trainer = _Trainer(model=None, optimizer=_Optimiser(), scheduler=None,
                       hooks=[_Recorder(log, stop_after=2)])
    trainer.train(0, 5)
    step = ["before_step", "after_forward", "after_backward", "after_step"]
    one_epoch = ["before_epoch", *step, *step, "after_epoch"]
    assert [n for n, _, _ in log] == ["before_train", *one_epoch, *one_epoch, "after_train"]
    assert [(e, s) for n, e, s in log if n == "after_step"] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert [r["epoch"] for r in trainer.history] == [1, 2] and trainer.iteration == 4
    assert trainer.history[0] == {"epoch": 1, "iterations": 2, "lr": 0.5, "loss": 2.0,
                                  "loss_classifier": 2.0, "loss_box_reg": 0.0,
                                  "loss_objectness": 0.0, "loss_rpn_box_reg": 0.0,
                                  "gate_mean": 4.0}
    assert trainer.hook_states() == {"recorder": len(log)}


def test_after_train_runs_when_a_step_fails():
    log = []

    class Failing(_Trainer):
        def run_step(self, batch):
            raise InputError("bad batch")

    with pytest.raises(InputError):
        Failing(None, _Optimiser(), None, [_Recorder(log)]).train(0, 3)
    assert log[-1][0] == "after_train"
