"""Mixed real + synthetic training, evaluated on the real test split.

The same model (``--model``, default ``raw-cam``) and recipe, trained

- on real data with synthetic shares of 0, 25, 50 and 75 % of the samples (``--shares``):
  the specs get weights ``real@(100 - s)`` and ``synth@s`` and every training sample is
  drawn from the synthetic data with probability ``s`` % (the weighted sampler of
  :func:`detector.data.spec.build_dataset`);
- on synthetic data only (``pretrain``), then fine-tuned on the real data from those weights
  (``finetune``: the pre-trained model as it is, a fresh optimiser and schedule);

and evaluated on the real test split. Equal budgets: every run sees as many training samples
as the 0 % run (the preset's epochs over the real training set): a mix's epochs draw exactly
as many samples as the real training set holds (``samples_per_epoch``); ``pretrain`` on one
synthetic dataset takes whole epochs of it, as close to that budget as they come (at least
one); ``finetune`` adds the budget again after ``pretrain``'s. Every run records its epochs
and samples in ``mix.csv``.

Outputs in ``--out``: ``experiment.yaml``, ``runs/NAME/`` (``share-25-seed0``,
``pretrain-seed0``, ``finetune-seed0`` ...), ``mix.md``, ``mix.csv`` (per arm: mean, std,
n), ``mix-runs.csv`` (per run: the metrics.json values), ``mix.png``, ``summary.json``.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from rawsight_format.atomic import atomic_write_text

from ..engine.distributed import on_main
from ..errors import InputError
from ..model.kinds import DEFAULT_KIND, MODEL_KINDS, kinds_phrase
from .presets import get_preset, kind_train_fields
from .report import METRICS, fmt_mean_std, markdown_table, mean_std, plot_share_curve, write_csv
from .runner import (
    RunOutcome,
    RunPlan,
    Runtime,
    apply_overrides,
    check_data,
    check_recipe,
    check_specs,
    execute,
    experiment_job,
    prepare_experiment_folder,
    read_experiment,
)

DEFAULT_SHARES = (0.0, 25.0, 50.0, 75.0)


@dataclass
class MixConfig:
    real: str
    synth: list[str]
    test: list[str]
    model: str = DEFAULT_KIND
    preset: str = "cpu-small"
    seeds: list[int] = field(default_factory=lambda: [0])
    shares: list[float] = field(default_factory=lambda: list(DEFAULT_SHARES))
    finetune: bool = True
    overrides: dict[str, Any] = field(default_factory=dict)
    recipe: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"experiment": "mix", "real": self.real, "synth": list(self.synth),
                "test": list(self.test), "model": self.model, "preset": self.preset,
                "seeds": list(self.seeds), "shares": list(self.shares),
                "finetune": self.finetune, "overrides": dict(self.overrides),
                "recipe": dict(self.recipe)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "experiment.yaml") -> "MixConfig":
        try:
            cfg = cls(real=str(d["real"]), synth=list(d["synth"]), test=list(d["test"]),
                      model=str(d["model"]), preset=str(d["preset"]),
                      seeds=[int(s) for s in d["seeds"]],
                      shares=[float(s) for s in d["shares"]], finetune=bool(d["finetune"]),
                      overrides=dict(d.get("overrides") or {}), recipe=dict(d["recipe"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: not a complete mix experiment ({exc})") from None
        _check(cfg)
        return cfg


def parse_shares(text: str) -> list[float]:
    """``"0,25,50,75"`` -> ``[0.0, 25.0, 50.0, 75.0]`` (percent, 0 <= s < 100, distinct).

    >>> parse_shares("0, 50")
    [0.0, 50.0]
    """
    try:
        vals = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--shares {text!r}: expected percentages such as 0,25,50,75") from None
    if not vals:
        raise InputError("--shares: give at least one percentage")
    return vals


def _check(cfg: MixConfig) -> None:
    from ..data.spec import parse_data_spec

    check_specs([cfg.real], "--real", weights=False)
    check_specs(cfg.synth, "--synth", weights=False)
    check_specs(cfg.test, "--test")
    if cfg.model not in MODEL_KINDS:
        raise InputError(f"--model must be {kinds_phrase()}, got {cfg.model!r}")
    bad = [s for s in cfg.shares if not 0 <= s < 100]
    if bad or len(set(cfg.shares)) != len(cfg.shares):
        raise InputError(f"--shares must be distinct percentages in [0, 100), got {cfg.shares}")
    if not cfg.seeds or len(set(cfg.seeds)) != len(cfg.seeds) or min(cfg.seeds) < 0:
        raise InputError(f"seeds must be distinct non-negative integers, got {cfg.seeds}")
    real, test = parse_data_spec(cfg.real), [parse_data_spec(t) for t in cfg.test]
    for t in test:
        if t.path.resolve() == real.path.resolve() and (t.split or None) == (real.split or None):
            raise InputError(f"--test {t}: the same items as --real {cfg.real}; test on the "
                             "real test split (e.g. PATH#test)")
    check_recipe(cfg.recipe, [cfg.model])


def default_test(real: str) -> list[str]:
    """The real data's test split: ``KIND:PATH#test``."""
    from ..data.spec import parse_data_spec

    s = parse_data_spec(real)
    return [(f"{s.kind}:" if s.kind else "") + f"{s.path}#test"]


def make_config(real: str, synth: Sequence[str], *, test: Sequence[str] | None = None,
                model: str = DEFAULT_KIND, preset: str = "cpu-small", seeds: int = 1,
                shares: Sequence[float] = DEFAULT_SHARES, finetune: bool = True,
                overrides: Mapping[str, Any] | None = None) -> MixConfig:
    """A checked :class:`MixConfig`. ``real`` without ``#SPLIT`` means its ``#train``."""
    from ..data.spec import parse_data_spec

    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise InputError(f"--seeds must be a positive integer, got {seeds!r}")
    r = parse_data_spec(real)
    if r.split is None:
        real = (f"{r.kind}:" if r.kind else "") + f"{r.path}#train"
    p = get_preset(preset)
    overrides = dict(overrides or {})
    cfg = MixConfig(real=real, synth=list(synth), test=list(test) if test else default_test(real),
                    model=model, preset=p.name, seeds=list(range(seeds)),
                    shares=[float(s) for s in shares], finetune=bool(finetune),
                    overrides=overrides, recipe=apply_overrides(p.resolved_recipe(), overrides))
    _check(cfg)
    return cfg


def load_config(folder: str | os.PathLike) -> MixConfig:
    return MixConfig.from_dict(read_experiment(folder, "mix"),
                               str(Path(folder) / "experiment.yaml"))


def _weighted(spec: str, weight: float) -> str:
    from ..data.spec import parse_data_spec

    s = dataclasses.replace(parse_data_spec(spec), weight=float(weight))
    return str(s)


def share_name(share: float) -> str:
    return f"share-{share:02g}" if share == int(share) else f"share-{share:g}".replace(".", "p")


def plan_runs(cfg: MixConfig, out: str | os.PathLike, n_real: int, n_synth: int
              ) -> list[RunPlan]:
    """The runs of the experiment; ``n_real``/``n_synth``: training items of each side."""
    from ..engine.train import TrainConfig

    out = Path(out)
    fields = kind_train_fields(cfg.recipe, cfg.model)
    epochs = int(fields.pop("epochs"))
    budget = epochs * n_real
    plans = []
    for seed in cfg.seeds:
        for share in cfg.shares:
            name = f"{share_name(share)}-seed{seed}"
            if share == 0:
                tc = TrainConfig(data=[cfg.real], out=str(out / "runs" / name), seed=seed,
                                 epochs=epochs, **fields)
            else:  # a weighted mix: epochs of exactly n_real draws, as the real-only run
                data = [_weighted(cfg.real, 100 - share)] + \
                       [_weighted(s, share / len(cfg.synth)) for s in cfg.synth]
                tc = TrainConfig(data=data, out=str(out / "runs" / name), seed=seed,
                                 epochs=epochs, samples_per_epoch=n_real, **fields)
            plans.append(RunPlan(name=name, train=tc, test=list(cfg.test),
                                 eval_batch=int(cfg.recipe.get("eval_batch", 4)),
                                 info={"experiment": "mix", "arm": share_name(share),
                                       "share": share, "seed": seed, "samples": budget}))
        if cfg.finetune:
            pre = f"pretrain-seed{seed}"
            if len(cfg.synth) > 1:  # weighted: the same draws per epoch as the real-only run
                e_pre, per_epoch = epochs, n_real
                tc = TrainConfig(data=list(cfg.synth), out=str(out / "runs" / pre), seed=seed,
                                 epochs=e_pre, samples_per_epoch=n_real, **fields)
            else:  # one dataset: whole epochs of it, as close to the budget as they come
                e_pre, per_epoch = max(1, round(budget / n_synth)), n_synth
                tc = TrainConfig(data=list(cfg.synth), out=str(out / "runs" / pre), seed=seed,
                                 epochs=e_pre, **fields)
            plans.append(RunPlan(name=pre, train=tc, test=list(cfg.test),
                                 eval_batch=int(cfg.recipe.get("eval_batch", 4)),
                                 info={"experiment": "mix", "arm": "pretrain", "share": 100.0,
                                       "seed": seed, "samples": e_pre * per_epoch}))
            name = f"finetune-seed{seed}"
            tc = TrainConfig(data=[cfg.real], out=str(out / "runs" / name), seed=seed,
                             epochs=epochs, init_checkpoint=str(out / "runs" / pre / "last.pt"),
                             **fields)
            plans.append(RunPlan(name=name, train=tc, test=list(cfg.test),
                                 eval_batch=int(cfg.recipe.get("eval_batch", 4)),
                                 info={"experiment": "mix", "arm": "finetune", "share": None,
                                       "seed": seed, "samples": epochs * n_real,
                                       "pretrain_samples": e_pre * per_epoch}, after=pre))
    return plans


@dataclass
class MixResult:
    out: Path
    outcomes: list[RunOutcome]
    arms: list[dict]
    files: dict[str, Path]

    @property
    def failed(self) -> list[RunOutcome]:
        return [o for o in self.outcomes if o.status != "done"]


ARM_TITLES = {"pretrain": "synthetic only (the pre-training run)",
              "finetune": "synthetic pre-training, then real fine-tuning"}


def run_mix(cfg: MixConfig, out: str | os.PathLike, runtime: Runtime | None = None) -> MixResult:
    runtime = runtime or Runtime()
    rep = kind_train_fields(cfg.recipe, cfg.model)["representation"]
    fill = cfg.recipe.get("fill_policy", "error")
    n_real = check_data([cfg.real], rep, "--real", fill)
    n_synth = check_data(cfg.synth, rep, "--synth", fill)
    n_test = check_data(cfg.test, rep, "--test", fill)
    with experiment_job(runtime) as ctx:  # torchrun: every run data-parallel, rank 0 writes
        out = on_main(ctx, prepare_experiment_folder, out, cfg.to_dict())
        plans = plan_runs(cfg, out, n_real, n_synth)
        outcomes = execute(plans, runtime, title="mix")
        arms = summarise(cfg, outcomes)
        files = on_main(ctx, write_reports, cfg, arms, outcomes, out, n_real=n_real,
                        n_synth=n_synth, n_test=n_test)
    return MixResult(out=out, outcomes=outcomes, arms=arms, files=files)


def summarise(cfg: MixConfig, outcomes: Sequence[RunOutcome]) -> list[dict]:
    order = [share_name(s) for s in cfg.shares] + (["pretrain", "finetune"] if cfg.finetune
                                                   else [])
    arms = []
    for arm in order:
        runs = [o for o in outcomes if o.plan.info["arm"] == arm]
        done = [o for o in runs if o.status == "done"]
        share = runs[0].plan.info["share"] if runs else None
        title = ARM_TITLES.get(arm) or (f"{share:g} % synthetic" if share is not None else arm)
        entry = {"arm": arm, "share": share, "title": title,
                 "runs": [o.plan.name for o in done], "seeds": [o.plan.info["seed"] for o in done],
                 "epochs": runs[0].plan.train.epochs if runs else None,
                 "samples": runs[0].plan.info["samples"] if runs else None,
                 "failed": [o.plan.name for o in runs if o.status != "done"]}
        for m in METRICS:
            mean, std, n = mean_std([o.metrics["overall"][m] for o in done])
            entry[m] = {"mean": mean, "std": std, "n": n}
        arms.append(entry)
    return arms


def write_reports(cfg: MixConfig, arms: list[dict], outcomes: Sequence[RunOutcome], out: Path,
                  *, n_real: int, n_synth: int, n_test: int) -> dict[str, Path]:
    from rawsight_format.jsonio import write_report_json

    files: dict[str, Path] = {}
    rows = []
    for a in arms:
        row = {"arm": a["arm"], "share": a["share"], "epochs": a["epochs"],
               "samples": a["samples"], "n": a["map"]["n"]}
        for m in METRICS:
            row[f"{m}_mean"], row[f"{m}_std"] = a[m]["mean"], a[m]["std"]
        rows.append(row)
    files["csv"] = write_csv(out / "mix.csv", rows,
                             ["arm", "share", "epochs", "samples", "n",
                              *(f"{m}_{s}" for m in METRICS for s in ("mean", "std"))])
    run_rows = []
    for o in outcomes:
        r = {"run": o.plan.name, "arm": o.plan.info["arm"], "share": o.plan.info["share"],
             "seed": o.plan.info["seed"], "status": o.status, "epochs": o.plan.train.epochs,
             "samples": o.plan.info["samples"], "data": " ".join(o.plan.train.data),
             "metrics_file": str(o.plan.eval_dir / "metrics.json")}
        if o.metrics is not None:
            r.update({m: o.metrics["overall"][m] for m in METRICS})
        run_rows.append(r)
    files["runs_csv"] = write_csv(out / "mix-runs.csv", run_rows,
                                  ["run", "arm", "share", "seed", "status", *METRICS, "epochs",
                                   "samples", "data", "metrics_file"])
    rc = cfg.recipe
    md = ["# Real + synthetic training", "",
          f"Model `{cfg.model}`, preset `{cfg.preset}` ({rc.get('backbone')}, batch "
          f"{rc.get('batch')}, lr {rc.get('lr')}); real `{cfg.real}` ({n_real} images), "
          f"synthetic `{' '.join(cfg.synth)}` ({n_synth} images); evaluated on "
          f"`{' '.join(cfg.test)}` ({n_test} images).",
          "Each run sees the same number of training samples as the real-only run "
          f"({rc.get('epochs')} epochs x {n_real} images), in whole epochs; the synthetic share "
          "is the probability that a sample is synthetic. Mean ± sample standard deviation over "
          f"seeds {', '.join(str(s) for s in cfg.seeds)}.", "",
          "![mix](mix.png)", ""]
    body = []
    for a in arms:
        body.append([a["title"], *(fmt_mean_std(a[m]["mean"], a[m]["std"]) for m in METRICS),
                     a["map"]["n"], a["epochs"], a["samples"],
                     ", ".join(a["failed"]) or ""])
    md += [markdown_table(["training", "mAP@0.5", "mAP@0.75", "mAP@[.5:.95]", "runs", "epochs",
                           "samples", "failed"], body), ""]
    if cfg.finetune:
        md.append("The fine-tuning run starts from the pre-training run's final weights and "
                  "trains as many real samples as the real-only run (so it has seen the "
                  "pre-training samples in addition).")
    files["md"] = atomic_write_text(out / "mix.md", "\n".join(md) + "\n")
    share_arms = [a for a in arms if a["arm"] not in ("pretrain", "finetune")]
    refs = [(ARM_TITLES[a["arm"]], a["map"]["mean"], a["map"]["std"]) for a in arms
            if a["arm"] in ARM_TITLES]
    files["png"] = plot_share_curve([a["share"] for a in share_arms],
                                    [a["map"]["mean"] for a in share_arms],
                                    [a["map"]["std"] for a in share_arms], refs, out / "mix.png",
                                    title=f"{cfg.model} on {' '.join(cfg.test)} "
                                          f"(preset {cfg.preset}, {len(cfg.seeds)} seed(s))")
    files["summary"] = write_report_json(out / "summary.json",
                                         {"experiment": "mix", "config": cfg.to_dict(),
                                          "arms": arms, "runs": run_rows})
    return files


__all__ = ["MixConfig", "MixResult", "make_config", "load_config", "plan_runs", "run_mix",
           "parse_shares", "default_test"]
