"""Stress tests: trained models on every value of a ``synth sweep``.

A sweep folder (``synth sweep --param P --values ...``) holds ``sweep.json`` and one
canonical dataset per value, ``<P>=<value>/``, all with the same scenes: only that camera
setting differs. Each trained run is evaluated on each value's dataset (its final weights,
``last.pt``; all items, or ``--split``), and the runs are grouped by model kind, so the
error bars are the spread over seeds.

Runs (``--runs DIR...``): a ``table1`` experiment folder (its ``runs/*``), a ``detector
train`` run folder (``last.pt``), or a folder of run folders. A run whose training has not
finished is an error (finish it first).

Outputs in ``--out``: ``experiment.yaml``, ``evals/RUN/SWEEP/<P>=<value>/metrics.json``
(kept on reruns), ``stress.csv`` (per sweep value and model: mean, std, n of the three
metrics), ``stress-runs.csv`` (per run and value: the metrics.json values),
``stress-<P>.png`` (mAP@[.5:.95] against the setting, one line per model, error bars over
seeds; log axis for ISO, exposure time and F-number), ``stress.md``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from rawsight_format.atomic import atomic_write_text

from ..engine.distributed import on_main
from ..errors import InputError
from ..model.kinds import MODEL_KINDS
from .report import (
    METRIC_TITLES,
    METRICS,
    fmt_mean_std,
    format_setting,
    markdown_table,
    mean_std,
    plot_lines,
    write_csv,
)
from .runner import (
    RUN_FILE,
    Runtime,
    evaluate_checkpoint,
    experiment_job,
    prepare_experiment_folder,
    read_experiment,
    read_json_file,
    say,
)

SWEEP_FILE = "sweep.json"
SWEEP_FORMAT = "rawsight-sweep"
_SAFE = re.compile(r"[^A-Za-z0-9_.=-]+")


@dataclass(frozen=True)
class RunRef:
    """A finished training run found under ``--runs``."""

    dir: Path
    checkpoint: Path
    kind: str
    seed: int
    source: Path                    # the --runs DIR it was found under
    arm: str | None = None          # mix experiments: share-25, pretrain, finetune ...
    label: str = ""                 # model group (kind, or kind + source when ambiguous)
    id: str = ""                    # unique folder name under evals/


@dataclass(frozen=True)
class SweepRef:
    dir: Path
    param: str
    values: tuple[float, ...]
    datasets: tuple[Path, ...]
    pair: bool = False
    name: str = ""


def _is_run_dir(d: Path) -> bool:
    return (d / "last.pt").is_file()


def _run_ref(d: Path, source: Path) -> RunRef:
    from ..checkpoint import load_checkpoint

    ckpt_path = d / "last.pt"
    ckpt = load_checkpoint(ckpt_path)
    tc = ckpt.get("train_config") or {}
    epochs, want = int(ckpt.get("epoch", 0)), tc.get("epochs")
    finished = (d / RUN_FILE).is_file() or (want is not None and epochs >= int(want))
    if not finished:
        raise InputError(f"{d}: training has not finished (epoch {epochs} of {want}); finish "
                         "it first (rerun its 'detector experiment table1' or 'detector train "
                         "--resume' command)")
    kind = str(ckpt["model_config"].get("kind"))
    arm = None
    if (d / RUN_FILE).is_file():  # a mix experiment's runs differ by arm, not only by kind
        arm = (read_json_file(d / RUN_FILE, "run record") or {}).get("arm")
    return RunRef(dir=d, checkpoint=ckpt_path, kind=kind, seed=int(tc.get("seed", 0)),
                  source=source, arm=arm)


def _group(r: RunRef) -> str:
    return r.kind if r.arm is None else f"{r.kind} {r.arm}"


def discover_runs(dirs: Sequence[str | os.PathLike]) -> list[RunRef]:
    """The finished runs under each ``--runs`` folder, labelled and with unique ids."""
    if not dirs:
        raise InputError("--runs: give at least one run or experiment folder")
    refs: list[RunRef] = []
    for given in dirs:
        d = Path(given)
        if not d.is_dir():
            raise InputError(f"--runs {d}: no such folder")
        if _is_run_dir(d):
            found = [d]
        else:
            base = d / "runs" if (d / "runs").is_dir() else d
            found = sorted(p for p in base.iterdir() if p.is_dir() and _is_run_dir(p))
        if not found:
            raise InputError(f"--runs {d}: no trained runs there (expected a run folder with "
                             "last.pt, a table1 experiment folder, or a folder of run folders)")
        refs += [_run_ref(p, d) for p in found]
    sources_per_kind: dict[str, set] = {}
    for r in refs:
        sources_per_kind.setdefault(_group(r), set()).add(r.source.resolve())
    out, used = [], set()
    for r in refs:
        g = _group(r)
        label = g if len(sources_per_kind[g]) == 1 else f"{g} ({r.source.name})"
        base = _SAFE.sub("_", f"{label.replace(' (', '-').rstrip(')')}-seed{r.seed}")
        rid, k = base, 2
        while rid in used:
            rid, k = f"{base}-{k}", k + 1
        used.add(rid)
        out.append(RunRef(**{**r.__dict__, "label": label, "id": rid}))
    order = {kind: i for i, kind in enumerate(MODEL_KINDS)}
    return sorted(out, key=lambda r: (order.get(r.kind, len(order)), r.label, r.seed))


def read_sweep(d: str | os.PathLike) -> SweepRef:
    """A ``synth sweep`` folder (its ``sweep.json`` and value datasets), checked."""
    from rawsight_format.schema import inside

    d = Path(d)
    path = d / SWEEP_FILE
    if not d.is_dir():
        raise InputError(f"--sweep {d}: no such folder")
    if not path.is_file():
        raise InputError(f"--sweep {d}: not a synth sweep folder (no {SWEEP_FILE}; make one with "
                         "'synth sweep --param iso --values ... --out DIR', and let it finish)")
    s = read_json_file(path, "sweep file")
    if not isinstance(s, dict) or s.get("format") != SWEEP_FORMAT:
        raise InputError(f"{path}: not a rawsight sweep file (no 'format: {SWEEP_FORMAT}')")
    try:
        param = str(s["param"])
        values = tuple(float(v) for v in s["values"])
        names = [str(n) for n in s["datasets"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: incomplete sweep file ({exc})") from None
    if len(values) != len(names) or not values:
        raise InputError(f"{path}: {len(values)} values but {len(names)} datasets")
    datasets = []
    for n in names:
        p = inside(d, n, str(path))
        if not (p / "manifest.json").is_file():
            raise InputError(f"{p}: the sweep's dataset for {n} is missing or unfinished "
                             "(no manifest.json); rerun the synth sweep command")
        datasets.append(p)
    order = sorted(range(len(values)), key=lambda i: values[i])
    return SweepRef(dir=d, param=param, values=tuple(values[i] for i in order),
                    datasets=tuple(datasets[i] for i in order), pair=bool(s.get("pair")),
                    name=_SAFE.sub("_", d.name) or "sweep")


@dataclass
class StressConfig:
    runs: list[str]
    sweeps: list[str]
    split: str | None = None
    batch: int = 4

    def to_dict(self) -> dict[str, Any]:
        return {"experiment": "stress", "runs": list(self.runs), "sweeps": list(self.sweeps),
                "split": self.split, "batch": self.batch}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "experiment.yaml") -> "StressConfig":
        try:
            return cls(runs=[str(r) for r in d["runs"]], sweeps=[str(s) for s in d["sweeps"]],
                       split=d.get("split"), batch=int(d.get("batch", 4)))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: not a complete stress experiment ({exc})") from None


def load_config(folder: str | os.PathLike) -> StressConfig:
    return StressConfig.from_dict(read_experiment(folder, "stress"),
                                  str(Path(folder) / "experiment.yaml"))


def _spec(dataset: Path, split: str | None) -> str:
    return str(dataset) + (f"#{split}" if split else "")


@dataclass
class StressResult:
    out: Path
    rows: list[dict]
    run_rows: list[dict]
    files: dict[str, Path] = field(default_factory=dict)


def run_stress(cfg: StressConfig, out: str | os.PathLike, runtime: Runtime | None = None
               ) -> StressResult:
    """Evaluate every run on every value of every sweep; tables and one figure per sweep."""
    runtime = runtime or Runtime()
    if isinstance(cfg.batch, bool) or cfg.batch < 1:
        raise InputError(f"--batch must be a positive integer, got {cfg.batch}")
    runs = discover_runs(cfg.runs)
    sweeps = [read_sweep(s) for s in cfg.sweeps]
    if len({s.dir.resolve() for s in sweeps}) != len(sweeps):
        raise InputError("--sweep: a sweep folder is given twice")
    names = [s.name for s in sweeps]
    sweeps = [SweepRef(**{**s.__dict__, "name": s.name if names.count(s.name) == 1
                          else f"{s.name}-{k}"}) for k, s in enumerate(sweeps)]
    if cfg.split:
        for s in sweeps:
            for ds in s.datasets:
                if not (ds / "splits" / f"{cfg.split}.txt").is_file():
                    raise InputError(f"--split {cfg.split}: {ds}/splits/{cfg.split}.txt does "
                                     "not exist")
    with experiment_job(runtime) as ctx:  # torchrun: gathered evaluations, rank 0 writes
        out = on_main(ctx, prepare_experiment_folder, out, cfg.to_dict())
        run_rows = _evaluate_all(cfg, runs, sweeps, out, runtime)
        rows = aggregate(run_rows)
        result = StressResult(out=out, rows=rows, run_rows=run_rows)
        result.files = on_main(ctx, write_reports, cfg, sweeps, runs, rows, run_rows, out)
    return result


def _evaluate_all(cfg: StressConfig, runs, sweeps, out: Path, runtime: Runtime) -> list[dict]:
    """Every run on every sweep value (kept evaluations are read back); one row each."""
    from ..checkpoint import model_from_checkpoint
    from ..device import resolve_device

    device = resolve_device(runtime.device)
    run_rows: list[dict] = []
    total = len(runs) * sum(len(s.values) for s in sweeps)
    done = 0
    for r in runs:
        model = None
        for s in sweeps:
            for v, ds in zip(s.values, s.datasets):
                done += 1
                spec = _spec(ds, cfg.split)
                eval_dir = out / "evals" / r.id / s.name / ds.name
                if model is None and not (eval_dir / "metrics.json").is_file():
                    model = model_from_checkpoint(r.checkpoint, device=device)
                m = evaluate_checkpoint(r.checkpoint, [spec], eval_dir, runtime=runtime,
                                        batch=cfg.batch, model=model,
                                        extra={"experiment": "stress", "sweep": str(s.dir),
                                               "param": s.param, "value": v,
                                               "run": str(r.dir)})
                o = m["overall"]
                say(f"[stress {done}/{total}] {r.id} on {s.param}={format_setting(s.param, v)}:"
                    f" mAP@[.5:.95] {o['map'] if o['map'] is None else round(o['map'], 4)}",
                    runtime.progress)
                run_rows.append({"sweep": s.name, "param": s.param, "value": v,
                                 "label": r.label, "kind": r.kind, "seed": r.seed, "run": r.id,
                                 "run_dir": str(r.dir), "dataset": spec,
                                 **{k: o[k] for k in METRICS}, "images": o["images"],
                                 "objects": o["objects"],
                                 "metrics_file": str(eval_dir / "metrics.json")})
    return run_rows


def aggregate(run_rows: Sequence[Mapping[str, Any]]) -> list[dict]:
    """Per (sweep, value, model label): mean, std and n of each metric over the runs."""
    groups: dict[tuple, list] = {}
    for r in run_rows:
        groups.setdefault((r["sweep"], r["param"], r["value"], r["label"]), []).append(r)
    rows = []
    for (sweep, param, value, label), rs in groups.items():
        row = {"sweep": sweep, "param": param, "value": value, "label": label,
               "kind": rs[0]["kind"], "seeds": " ".join(str(r["seed"]) for r in rs)}
        for m in METRICS:
            mean, std, n = mean_std([r[m] for r in rs])
            row[f"{m}_mean"], row[f"{m}_std"] = mean, std
            row["n"] = n
        row["images"], row["objects"] = rs[0]["images"], rs[0]["objects"]
        rows.append(row)
    return rows


def _plot_name(sweep: SweepRef, sweeps: Sequence[SweepRef]) -> str:
    same = [s for s in sweeps if s.param == sweep.param]
    if len(same) == 1:
        return f"stress-{sweep.param}.png"
    return f"stress-{sweep.param}-{sweep.name}.png"


def write_reports(cfg: StressConfig, sweeps, runs, rows, run_rows, out: Path) -> dict[str, Path]:
    files: dict[str, Path] = {}
    cols = ["sweep", "param", "value", "label", "kind", "n", "seeds"]
    cols += [f"{m}_{s}" for m in METRICS for s in ("mean", "std")] + ["images", "objects"]
    files["csv"] = write_csv(out / "stress.csv", rows, cols)
    files["runs_csv"] = write_csv(out / "stress-runs.csv", run_rows,
                                  ["sweep", "param", "value", "label", "kind", "seed", "run",
                                   *METRICS, "images", "objects", "dataset", "run_dir",
                                   "metrics_file"])
    labels = list(dict.fromkeys(r.label for r in runs))
    md = ["# Stress test: mAP against one camera setting", "",
          f"Runs: {', '.join(f'`{r}`' for r in cfg.runs)}; "
          f"{'split ' + cfg.split if cfg.split else 'all items'} of each sweep value. "
          "Mean ± sample standard deviation over seeds (n - 1).", ""]
    for s in sweeps:
        lines = []
        for label in labels:
            sel = [next((r for r in rows if r["sweep"] == s.name and r["label"] == label
                         and r["value"] == v), None) for v in s.values]
            lines.append((label, list(s.values), [r and r["map_mean"] for r in sel],
                          [r and r["map_std"] for r in sel]))
        n_img = next((r["images"] for r in rows if r["sweep"] == s.name), 0)
        title = (f"{s.name}: {s.param} sweep ({'ISO x time constant, ' if s.pair else ''}"
                 f"{n_img} images per value); mean ± std over seeds")
        name = _plot_name(s, sweeps)
        files[f"png:{s.name}"] = plot_lines(s.param, lines, out / name, title=title)
        md += [f"## {s.param} ({s.dir})", "", f"![{s.param}]({name})", ""]
        head = [s.param] + [f"{label} {METRIC_TITLES['map']}" for label in labels] + \
               [f"{label} {METRIC_TITLES['map_50']}" for label in labels]
        body = []
        for v in s.values:
            cells = [format_setting(s.param, v)]
            for metric in ("map", "map_50"):
                for label in labels:
                    r = next((r for r in rows if r["sweep"] == s.name and r["label"] == label
                              and r["value"] == v), None)
                    cells.append(fmt_mean_std(r[f"{metric}_mean"], r[f"{metric}_std"])
                                 if r else "-")
            body.append(cells)
        md += [markdown_table(head, body), ""]
    md.append("Files: `stress.csv` (per value and model), `stress-runs.csv` (per run), "
              "`evals/RUN/SWEEP/VALUE/metrics.json`.")
    files["md"] = atomic_write_text(out / "stress.md", "\n".join(md) + "\n")
    return files


__all__ = ["RunRef", "SweepRef", "StressConfig", "StressResult", "discover_runs", "read_sweep",
           "run_stress", "aggregate", "load_config"]
