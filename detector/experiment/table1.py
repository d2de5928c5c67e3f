"""The paper's Table I protocol: ``rgb``, ``raw`` and ``raw-cam`` with one recipe, same data.

Every kind is trained with the same recipe (:mod:`.presets`, ``--set`` overrides) on the
same training specs, once per seed, and evaluated (its final weights, ``last.pt``) on the
same test specs with pycocotools (:func:`detector.engine.evaluate.evaluate_model`).
Outputs in the experiment folder:

- ``table1.md``: the paper's table (mAP@0.5, mAP@0.75, mAP@[.5:.95]), mean ± sample std
  over seeds, the paper's own numbers beside them; paired differences (raw - rgb,
  raw-cam - raw, same seed); per-class results; one row per run.
- ``table1.csv``: one row per kind and class (``all``, ``car``, ``person``, ``bicycle``):
  ``*_mean``, ``*_std``, ``n`` and the paper's numbers (class ``all``).
- ``table1-runs.csv``: one row per run and class: the values of its ``metrics.json``.
- ``table1.png``: the overall metrics as bars with error bars, the paper's beside them.
- ``summary.json``: all of the above as data.

Seeds: the seed of run ``k`` is ``k`` (0, 1, 2, ...): it seeds the initial weights, the
data order and the augmentation (:func:`detector.engine.train.train`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from rawsight_format.atomic import atomic_write_text

from ..engine.distributed import on_main
from ..errors import InputError
from ..model.kinds import MODEL_KINDS, kind_spec
from .presets import get_preset, kind_train_fields
from .report import (
    METRIC_TITLES,
    METRICS,
    fmt,
    fmt_mean_std,
    fmt_signed,
    markdown_table,
    mean_std,
    plot_grouped_bars,
    write_csv,
)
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

KINDS = MODEL_KINDS
CLASSES = ("car", "person", "bicycle")

#: The paper's Table I (PASCAL RAW, 80/20 split, COCO-style mAP; /work/shared/PAPER.md).
PAPER_TABLE1: dict[str, dict[str, Any]] = {
    "rgb": {"input": "RGB (the dataset's JPGs)", "model": "Faster R-CNN",
            "map_50": 0.6349, "map_75": 0.5163, "map": 0.4345},
    "raw": {"input": "raw Bayer", "model": "Faster R-CNN",
            "map_50": 0.5892, "map_75": 0.4607, "map": 0.3938},
    "raw-cam": {"input": "raw Bayer", "model": "+ camera parameters",
                "map_50": 0.6213, "map_75": 0.5039, "map": 0.4104},
}
#: Paired differences the table reports (a - b, same seed): each kind against each one listed
#: before it, nearest first (raw - rgb, raw-cam - raw, raw-cam - rgb).
DIFFERENCES = tuple((a, b) for i, a in enumerate(KINDS) for b in reversed(KINDS[:i]))


@dataclass
class Table1Config:
    """A whole Table I experiment (what ``experiment.yaml`` holds)."""

    train: list[str]
    test: list[str]
    preset: str = "cpu-small"
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    kinds: list[str] = field(default_factory=lambda: list(KINDS))
    overrides: dict[str, Any] = field(default_factory=dict)
    recipe: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"experiment": "table1", "train": list(self.train), "test": list(self.test),
                "preset": self.preset, "seeds": list(self.seeds), "kinds": list(self.kinds),
                "overrides": dict(self.overrides), "recipe": dict(self.recipe)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "experiment.yaml") -> "Table1Config":
        try:
            cfg = cls(train=list(d["train"]), test=list(d["test"]), preset=str(d["preset"]),
                      seeds=[int(s) for s in d["seeds"]], kinds=list(d["kinds"]),
                      overrides=dict(d.get("overrides") or {}), recipe=dict(d["recipe"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: not a complete table1 experiment ({exc})") from None
        _check_config(cfg)
        return cfg


def _check_config(cfg: Table1Config) -> None:
    check_specs(cfg.train, "--train")
    check_specs(cfg.test, "--test")
    if not cfg.seeds or len(set(cfg.seeds)) != len(cfg.seeds) or min(cfg.seeds) < 0:
        raise InputError(f"seeds must be distinct non-negative integers, got {cfg.seeds}")
    bad = [k for k in cfg.kinds if k not in KINDS]
    if bad or not cfg.kinds or len(set(cfg.kinds)) != len(cfg.kinds):
        raise InputError(f"--kinds: choose among {', '.join(KINDS)} (each once), got "
                         f"{', '.join(cfg.kinds) or 'none'}")
    check_recipe(cfg.recipe, cfg.kinds)


def make_config(train: Sequence[str], test: Sequence[str], *, preset: str = "cpu-small",
                seeds: int = 3, kinds: Sequence[str] = KINDS,
                overrides: Mapping[str, Any] | None = None) -> Table1Config:
    """A checked :class:`Table1Config` from command-line style arguments."""
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise InputError(f"--seeds must be a positive integer, got {seeds!r}")
    p = get_preset(preset)
    overrides = dict(overrides or {})
    cfg = Table1Config(train=list(train), test=list(test), preset=p.name,
                       seeds=list(range(seeds)), kinds=list(kinds), overrides=overrides,
                       recipe=apply_overrides(p.resolved_recipe(), overrides))
    _check_config(cfg)
    return cfg


def load_config(folder: str | os.PathLike) -> Table1Config:
    """The :class:`Table1Config` of an experiment folder (``--from DIR``)."""
    d = read_experiment(folder, "table1")
    return Table1Config.from_dict(d, str(Path(folder) / "experiment.yaml"))


def run_name(kind: str, seed: int) -> str:
    return f"{kind}-seed{seed}"


def plan_runs(cfg: Table1Config, out: str | os.PathLike) -> list[RunPlan]:
    """Seed-major order: every kind of seed 0 first, so a partial run is already a table."""
    from ..engine.train import TrainConfig

    out = Path(out)
    plans = []
    for seed in cfg.seeds:
        for kind in cfg.kinds:
            name = run_name(kind, seed)
            fields = kind_train_fields(cfg.recipe, kind)
            tc = TrainConfig(data=list(cfg.train), out=str(out / "runs" / name), seed=seed,
                             **fields)
            plans.append(RunPlan(name=name, train=tc, test=list(cfg.test),
                                 eval_batch=int(cfg.recipe.get("eval_batch", 4)),
                                 info={"experiment": "table1", "kind": kind, "seed": seed}))
    return plans


@dataclass
class Table1Result:
    out: Path
    outcomes: list[RunOutcome]
    summary: dict
    files: dict[str, Path]

    @property
    def failed(self) -> list[RunOutcome]:
        return [o for o in self.outcomes if o.status != "done"]


def run_table1(cfg: Table1Config, out: str | os.PathLike, runtime: Runtime | None = None
               ) -> Table1Result:
    """Run (or continue) the experiment into ``out`` and write its tables and figure."""
    runtime = runtime or Runtime()
    out = Path(out)
    sizes = {}
    for kind in cfg.kinds:  # every dataset is read and checked before any training
        rep = kind_train_fields(cfg.recipe, kind)["representation"]
        fill = cfg.recipe.get("fill_policy", "error")
        if rep not in sizes:
            sizes[rep] = (check_data(cfg.train, rep, "--train", fill),
                          check_data(cfg.test, rep, "--test", fill))
    with experiment_job(runtime) as ctx:  # torchrun: every run data-parallel, rank 0 writes
        on_main(ctx, prepare_experiment_folder, out, cfg.to_dict())
        plans = plan_runs(cfg, out)
        outcomes = execute(plans, runtime, title="table1")
        summary = summarise(cfg, outcomes)
        summary["images"] = {"train": next(iter(sizes.values()))[0],
                             "test": next(iter(sizes.values()))[1]}
        files = on_main(ctx, write_reports, cfg, summary, out)
    return Table1Result(out=out, outcomes=outcomes, summary=summary, files=files)


# --------------------------------------------------------------------------- summary


def _class_metrics(metrics: Mapping[str, Any], cls: str) -> dict[str, Any]:
    if cls == "all":
        src = metrics["overall"]
    else:
        src = (metrics.get("per_class") or {}).get(cls) or {}
    return {m: src.get(m) for m in METRICS} | {"objects": src.get("objects")}


def summarise(cfg: Table1Config, outcomes: Sequence[RunOutcome]) -> dict:
    """Per-run values and per-kind statistics (plain data, see the module doc)."""
    runs = []
    for o in outcomes:
        entry = {"name": o.plan.name, "kind": o.plan.info["kind"], "seed": o.plan.info["seed"],
                 "status": o.status, "error": o.error,
                 "metrics_file": str(o.plan.eval_dir / "metrics.json")}
        if o.metrics is not None:
            entry["classes"] = {c: _class_metrics(o.metrics, c) for c in ("all", *CLASSES)}
            entry["epochs"] = (o.run or {}).get("epochs")
        runs.append(entry)
    kinds = {}
    for kind in cfg.kinds:
        done = [r for r in runs if r["kind"] == kind and r["status"] == "done"]
        per_class = {}
        for c in ("all", *CLASSES):
            stats = {}
            for m in METRICS:
                mean, std, n = mean_std([r["classes"][c][m] for r in done])
                stats[m] = {"mean": mean, "std": std, "n": n}
            objs = [r["classes"][c]["objects"] for r in done]
            stats["objects"] = objs[0] if objs else None
            per_class[c] = stats
        kinds[kind] = {"runs": [r["name"] for r in done], "seeds": [r["seed"] for r in done],
                       "classes": per_class}
    diffs = []
    for a, b in DIFFERENCES:
        if a not in cfg.kinds or b not in cfg.kinds:
            continue
        by_seed = {}
        for r in runs:
            if r["status"] == "done" and r["kind"] in (a, b):
                by_seed.setdefault(r["seed"], {})[r["kind"]] = r["classes"]["all"]
        pairs = {s: v for s, v in by_seed.items() if a in v and b in v}
        d = {"a": a, "b": b, "seeds": sorted(pairs)}
        for m in METRICS:
            vals = [v[a][m] - v[b][m] for v in pairs.values()
                    if v[a][m] is not None and v[b][m] is not None]
            mean, std, n = mean_std(vals)
            d[m] = {"mean": mean, "std": std, "n": n,
                    "wins": sum(1 for x in vals if x > 0)}
        diffs.append(d)
    return {"experiment": "table1", "preset": cfg.preset, "recipe": cfg.recipe,
            "train": cfg.train, "test": cfg.test, "seeds": cfg.seeds, "runs": runs,
            "kinds": kinds, "differences": diffs, "paper": PAPER_TABLE1}


def _input_label(cfg: Table1Config, kind: str) -> str:
    if not kind_spec(kind).raw_input:
        return "RGB (sRGB renditions)"
    rep = cfg.recipe.get("raw_representation", "mosaic")
    return f"raw Bayer ({rep})"


def write_reports(cfg: Table1Config, summary: dict, out: Path) -> dict[str, Path]:
    from rawsight_format.jsonio import write_report_json

    files = {}
    # -- table1-runs.csv ------------------------------------------------------------
    run_rows = []
    for r in summary["runs"]:
        if r["status"] != "done":
            run_rows.append({"run": r["name"], "kind": r["kind"], "seed": r["seed"],
                             "class": "all", "status": r["status"]})
            continue
        for c in ("all", *CLASSES):
            v = r["classes"][c]
            run_rows.append({"run": r["name"], "kind": r["kind"], "seed": r["seed"], "class": c,
                             "status": r["status"], **{m: v[m] for m in METRICS},
                             "objects": v["objects"], "epochs": r.get("epochs"),
                             "metrics_file": r["metrics_file"]})
    files["runs_csv"] = write_csv(out / "table1-runs.csv", run_rows,
                                  ["run", "kind", "seed", "class", "status", *METRICS,
                                   "objects", "epochs", "metrics_file"])
    # -- table1.csv -------------------------------------------------------------------
    rows = []
    for kind in cfg.kinds:
        k = summary["kinds"][kind]
        for c in ("all", *CLASSES):
            s = k["classes"][c]
            row = {"kind": kind, "input": _input_label(cfg, kind),
                   "model": PAPER_TABLE1[kind]["model"], "class": c,
                   "n": s["map"]["n"], "objects": s["objects"]}
            for m in METRICS:
                row[f"{m}_mean"] = s[m]["mean"]
                row[f"{m}_std"] = s[m]["std"]
                row[f"paper_{m}"] = PAPER_TABLE1[kind][m] if c == "all" else None
            rows.append(row)
    cols = ["kind", "input", "model", "class", "n"]
    cols += [f"{m}_{s}" for m in METRICS for s in ("mean", "std")]
    cols += [f"paper_{m}" for m in METRICS] + ["objects"]
    files["csv"] = write_csv(out / "table1.csv", rows, cols)
    # -- table1.md --------------------------------------------------------------------
    files["md"] = atomic_write_text(out / "table1.md", table1_markdown(cfg, summary))
    # -- table1.png -------------------------------------------------------------------
    groups = [METRIC_TITLES[m] for m in METRICS]
    series = []
    for kind in cfg.kinds:
        s = summary["kinds"][kind]["classes"]["all"]
        series.append((f"{kind} (ours, n={s['map']['n']})", [s[m]["mean"] for m in METRICS],
                       [s[m]["std"] for m in METRICS], {"color": _colour(kind)}))
    for kind in cfg.kinds:
        series.append((f"{kind} (paper)", [PAPER_TABLE1[kind][m] for m in METRICS],
                       [None] * 3, {"color": _colour(kind), "alpha": 0.35, "hatch": "//"}))
    files["png"] = plot_grouped_bars(
        groups, series, out / "table1.png",
        title=f"Table I: {', '.join(cfg.train)} -> {', '.join(cfg.test)} "
              f"(preset {cfg.preset}; mean ± std over seeds)",
        note="paper: PASCAL RAW, ResNet-50, 500 epochs, one run each (reference only)")
    files["summary"] = write_report_json(out / "summary.json", summary)
    return files


def _colour(kind: str) -> str:
    from .report import KIND_COLOURS

    return KIND_COLOURS.get(kind, "#888888")


def table1_markdown(cfg: Table1Config, summary: dict) -> str:
    n_seeds = len(cfg.seeds)
    r = cfg.recipe
    lines = [
        "# Table I: RGB vs raw vs raw + camera parameters",
        "",
        f"Train `{' '.join(cfg.train)}`, test `{' '.join(cfg.test)}`"
        + (f" ({summary['images']['train']} / {summary['images']['test']} images)"
           if summary.get("images") else "") + ".",
        f"Preset `{cfg.preset}`"
        + (f" with `--set {' '.join(f'{k}={v}' for k, v in cfg.overrides.items())}`"
           if cfg.overrides else "")
        + f": {r.get('backbone')} + FPN, {r.get('epochs')} epoch"
          f"{'s' if r.get('epochs') != 1 else ''}, batch {r.get('batch')}, "
          f"lr {r.get('lr')} ({r.get('schedule')}), raw input {r.get('raw_representation')}; "
          f"final weights (`last.pt`) evaluated.",
        f"COCO mAP with pycocotools (area all, 100 detections); mean ± sample standard "
        f"deviation (n - 1) over {n_seeds} seed{'s' if n_seeds != 1 else ''} "
        f"({', '.join(str(s) for s in cfg.seeds)}).",
        "",
    ]
    head = ["input", "model", "mAP@0.5", "mAP@0.75", "mAP@[.5:.95]", "runs",
            "paper mAP@0.5", "paper mAP@0.75", "paper mAP@[.5:.95]"]
    rows = []
    for kind in cfg.kinds:
        s = summary["kinds"][kind]["classes"]["all"]
        p = PAPER_TABLE1[kind]
        rows.append([_input_label(cfg, kind), p["model"],
                     *(fmt_mean_std(s[m]["mean"], s[m]["std"]) for m in METRICS),
                     s["map"]["n"], *(f"{p[m]:.4f}" for m in METRICS)])
    lines += [markdown_table(head, rows), ""]
    lines.append("The paper's numbers (PASCAL RAW, ResNet-50, 500 epochs, one run each) are "
                 "for reference: different data, model size and training budget.")
    lines.append("")
    if summary["differences"]:
        lines += ["## Paired differences (same seed)", ""]
        drows = []
        for d in summary["differences"]:
            pa, pb = PAPER_TABLE1[d["a"]], PAPER_TABLE1[d["b"]]
            drows.append([f"{d['a']} - {d['b']}",
                          *(fmt_signed(d[m]["mean"], d[m]["std"]) for m in METRICS),
                          f"{d['map']['wins']} / {d['map']['n']}",
                          *(f"{pa[m] - pb[m]:+.4f}" for m in METRICS)])
        lines += [markdown_table(["difference", "mAP@0.5", "mAP@0.75", "mAP@[.5:.95]",
                                  "seeds where a > b (mAP@[.5:.95])", "paper mAP@0.5",
                                  "paper mAP@0.75", "paper mAP@[.5:.95]"], drows), ""]
    lines += ["## Per class", "",
              "mAP@[.5:.95] / mAP@0.5, mean ± std over seeds; objects: test objects of the "
              "class (not difficult).", ""]
    crows = []
    for kind in cfg.kinds:
        cl = summary["kinds"][kind]["classes"]
        crows.append([kind] + [f"{fmt_mean_std(cl[c]['map']['mean'], cl[c]['map']['std'])} / "
                               f"{fmt_mean_std(cl[c]['map_50']['mean'], cl[c]['map_50']['std'])}"
                               for c in CLASSES])
    objs = summary["kinds"][cfg.kinds[0]]["classes"]
    crows.append(["objects"] + [str(objs[c]["objects"]) if objs[c]["objects"] is not None
                                else "-" for c in CLASSES])
    lines += [markdown_table(["model", *CLASSES], crows), ""]
    lines += ["## Runs", ""]
    rrows = []
    for run in summary["runs"]:
        if run["status"] == "done":
            a = run["classes"]["all"]
            rrows.append([run["name"], run["seed"], *(fmt(a[m]) for m in METRICS),
                          run.get("epochs"), "done"])
        else:
            rrows.append([run["name"], run["seed"], "-", "-", "-", "-",
                          f"{run['status']}: {(run['error'] or '')[:120]}"])
    lines += [markdown_table(["run", "seed", "mAP@0.5", "mAP@0.75", "mAP@[.5:.95]", "epochs",
                              "status"], rrows), ""]
    lines.append("Files: `table1.csv` (per kind and class), `table1-runs.csv` (per run), "
                 "`table1.png`, `runs/NAME/` (config.yaml, metrics.csv, eval/metrics.json, "
                 "eval/precision_recall.png).")
    return "\n".join(lines) + "\n"


__all__ = ["KINDS", "PAPER_TABLE1", "Table1Config", "Table1Result", "make_config",
           "load_config", "plan_runs", "run_table1", "summarise", "write_reports"]
