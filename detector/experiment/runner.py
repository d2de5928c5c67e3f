"""What every experiment shares: ``experiment.yaml``, ``--set`` overrides, train-or-resume a
run, evaluate it once.

An experiment folder::

    DIR/
      experiment.yaml        the whole experiment (recipe resolved): --from DIR reruns it
      runs/NAME/             a `detector train` run folder: config.yaml (resolved), last.pt,
                             metrics.csv, tb/ ...; run.json once training finished;
                             eval/metrics.json + eval/precision_recall.png once evaluated
      ...                    the experiment's tables and figures

Resuming: a run with ``run.json`` and ``last.pt`` is finished and kept; a run with only
``last.pt`` continues from it (:func:`detector.engine.train.train` with ``resume=True``
ends with the same weights as an uninterrupted run); an evaluation whose
``metrics.json`` and plot exist for the same checkpoint and data is kept.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from rawsight_format.atomic import atomic_write_text
from rawsight_format.version import rawsight_version
from rawsight_format.yamlio import read_yaml

from ..engine.config import parse_set
from ..errors import InputError
from ..model.kinds import kind_spec
from .presets import PER_RUN_FIELDS, RECIPE_EXTRA_KEYS, RUNTIME_FIELDS, kind_train_fields

EXPERIMENT_FILE = "experiment.yaml"
FORMAT = "rawsight-experiment"
FORMAT_VERSION = 1
RUN_FILE = "run.json"
#: experiment.yaml keys that do not change what an experiment computes.
VOLATILE_KEYS = ("created_by",)


# --------------------------------------------------------------------------- small files


def dump_yaml(obj: Any) -> str:
    import yaml

    return yaml.safe_dump(obj, sort_keys=False, default_flow_style=None, allow_unicode=True)


def read_json_file(path: Path, what: str) -> Any:
    import json

    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file ({what})") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable {what} ({exc})") from None


# --------------------------------------------------------------------------- experiment.yaml


def read_experiment(folder: str | os.PathLike, kind: str) -> dict:
    """``folder/experiment.yaml`` of an experiment of ``kind`` (table1, stress, mix), checked."""
    folder = Path(folder)
    path = folder / EXPERIMENT_FILE
    if not folder.is_dir():
        raise InputError(f"{folder}: no such experiment folder")
    if not path.is_file():
        raise InputError(f"{folder}: not an experiment folder (no {EXPERIMENT_FILE})")
    data = read_yaml(path, "experiment file")
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputError(f"{path}: not a rawsight experiment file (no 'format: {FORMAT}')")
    if int(data.get("format_version", 0)) > FORMAT_VERSION:
        raise InputError(f"{path}: format_version {data.get('format_version')} is newer than "
                         f"this rawsight reads ({FORMAT_VERSION})")
    if data.get("experiment") != kind:
        raise InputError(f"{path}: a {data.get('experiment')!r} experiment, not {kind!r} "
                         f"(use 'detector experiment {data.get('experiment')} --from {folder}')")
    return data


def _identity(d: Mapping) -> dict:
    return {k: v for k, v in d.items() if k not in VOLATILE_KEYS}


def _differences(a: Any, b: Any, prefix: str = "") -> list[str]:
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        out = []
        for k in list(a) + [k for k in b if k not in a]:
            out += _differences(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    return [] if a == b else [prefix.rstrip(".")]


def prepare_experiment_folder(out: str | os.PathLike, spec: Mapping[str, Any]) -> Path:
    """Create ``out`` with ``experiment.yaml`` = ``spec``, or check that the one there is the
    same experiment (then it continues: finished runs are kept)."""
    out = Path(out)
    path = out / EXPERIMENT_FILE
    doc = {"format": FORMAT, "format_version": FORMAT_VERSION, **spec,
           "created_by": {"rawsight": rawsight_version()}}
    doc = _plain(doc)
    if path.exists():
        old = read_experiment(out, spec["experiment"])
        diff = _differences(_identity(old), _identity(doc))
        if diff:
            raise InputError(
                f"{out} holds another {spec['experiment']} experiment (differs in "
                f"{', '.join(diff[:6])}{' ...' if len(diff) > 6 else ''}); continue it with "
                f"'detector experiment {spec['experiment']} --from {out}', or choose another --out")
        return out
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        raise InputError(f"--out {out}: the folder is not empty and holds no {EXPERIMENT_FILE}; "
                         "choose a new or empty folder")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, dump_yaml(doc))
    return out


def _plain(obj: Any) -> Any:
    """Tuples to lists, numpy scalars to Python numbers (so YAML round trips compare equal)."""
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        return obj.item()
    return obj


# --------------------------------------------------------------------------- --set overrides


def recipe_keys() -> set[str]:
    from ..engine.config import TrainConfig

    names = {f.name for f in dataclasses.fields(TrainConfig)}
    return (names - set(PER_RUN_FIELDS) - set(RUNTIME_FIELDS) - {"init_checkpoint"}) \
        | set(RECIPE_EXTRA_KEYS)


def apply_overrides(recipe: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """The recipe with ``--set`` overrides applied (``a.b`` sets key ``b`` of mapping ``a``)."""
    out = copy.deepcopy(dict(recipe))
    allowed = recipe_keys()
    for key, value in overrides.items():
        top, _, sub = key.partition(".")
        if top not in allowed:
            raise InputError(f"--set {key}: unknown recipe setting {top!r}; settings: "
                             f"{', '.join(sorted(allowed))} (model knobs as model_options.NAME)")
        if sub:
            if top not in ("model_options", "rgb_model_options", "raw_model_options",
                           "augment_options"):
                raise InputError(f"--set {key}: only model_options.NAME, "
                                 "rgb_model_options.NAME, raw_model_options.NAME and "
                                 "augment_options.NAME take a sub-key")
            d = dict(out.get(top) or {})
            d[sub] = value
            out[top] = d
        else:
            out[top] = value
    return out


def check_recipe(recipe: Mapping[str, Any], kinds: Sequence[str]) -> None:
    """Fail before any training when the recipe cannot build a run or a model of each kind."""
    from ..engine.config import TrainConfig
    from ..model import ModelConfig

    for kind in kinds:
        fields = kind_train_fields(recipe, kind)
        try:
            cfg = TrainConfig(data=["-"], out="-", **fields).resolved(steps_per_epoch=1)
        except TypeError as exc:
            raise InputError(f"recipe: {exc}") from None
        allowed = kind_spec(kind).representations
        if cfg.representation not in allowed:
            raise InputError(f"recipe: raw_representation must be {' or '.join(allowed)}, got "
                             f"{cfg.representation!r}")
        try:
            ModelConfig(kind=kind, backbone=cfg.backbone, representation=cfg.representation,
                        gate=cfg.gate, attention=cfg.attention, **cfg.model_options)
        except (TypeError, ValueError) as exc:
            raise InputError(f"recipe ({kind} model): {exc}") from None
        eb = recipe.get("eval_batch", 4)
        if isinstance(eb, bool) or not isinstance(eb, int) or eb < 1:
            raise InputError(f"recipe: eval_batch must be a positive integer, got {eb!r}")


def check_specs(specs: Sequence[str], what: str, *, weights: bool = True) -> list[str]:
    """Parse dataset specs (clear errors), returning them as given."""
    from ..data.spec import parse_data_spec

    if not specs:
        raise InputError(f"{what}: give at least one dataset spec ([KIND:]PATH[#SPLIT][@WEIGHT])")
    out = []
    for s in specs:
        spec = parse_data_spec(s)
        if not weights and "@" in str(s):
            raise InputError(f"{what} {s!r}: the experiment sets the weights itself; drop "
                             f"'@{spec.weight:g}'")
        if not spec.path.is_dir():
            raise InputError(f"{what} {s!r}: {spec.path} is not a dataset folder")
        out.append(str(s))
    return out


def check_data(specs: Sequence[str], representation: str, what: str,
               fill_policy: str = "error") -> int:
    """Build the datasets once (reads and checks every meta file); their total size."""
    from ..data.spec import build_dataset

    try:
        ds, _, _ = build_dataset(list(specs), representation, fill_policy=fill_policy)
    except InputError as exc:
        raise InputError(f"{what}: {exc}") from None
    return len(ds)


# --------------------------------------------------------------------------- runs


@dataclass
class Runtime:
    """How runs execute (not part of what they compute)."""

    device: str = "auto"
    workers: int = 0
    progress: bool = True
    report_only: bool = False       # train and evaluate nothing: tables of finished runs

    def apply(self, cfg):
        return dataclasses.replace(cfg, device=self.device, workers=self.workers,
                                   progress=self.progress)


@contextlib.contextmanager
def experiment_job(runtime: Runtime):
    """The ``torchrun`` process group, held for a whole experiment (every run, evaluation and
    report); yields the :class:`~detector.engine.distributed.DistContext` (one process: no
    group). Under it, :func:`execute` trains each run with all ranks, evaluations are
    gathered on rank 0, and rank 0 alone takes the run locks and writes the files."""
    from ..device import resolve_device
    from ..engine.distributed import context_from_env, joined

    ctx = context_from_env()
    with joined(ctx, resolve_device(runtime.device)):  # one process: joins nothing
        yield ctx


@dataclass
class RunPlan:
    """One training run of an experiment and the test data it is evaluated on."""

    name: str
    train: Any                      # TrainConfig, out = DIR/runs/NAME
    test: list[str]
    eval_batch: int = 4
    info: dict = field(default_factory=dict)   # kind, seed, share ... (copied to run.json)
    after: str | None = None        # name of a run that must finish first (fine-tuning)

    @property
    def dir(self) -> Path:
        return Path(self.train.out)

    @property
    def eval_dir(self) -> Path:
        return self.dir / "eval"


@dataclass
class RunOutcome:
    plan: RunPlan
    status: str                     # done | failed | skipped
    metrics: dict | None = None
    run: dict | None = None
    error: str | None = None
    trained_now: bool = False
    evaluated_now: bool = False


def say(msg: str, progress: bool = True) -> None:
    """A status line that does not break tqdm bars (rank 0's alone under ``torchrun``)."""
    from ..engine.distributed import context_from_env

    if not context_from_env().is_main:
        return
    if not progress:
        print(msg, file=sys.stderr)
        return
    from rawsight_format.progress import write_line

    write_line(msg, sys.stderr)


def read_run_status(run_dir: Path) -> dict | None:
    """``run.json`` of a finished run (``None`` while training is not finished)."""
    path = run_dir / RUN_FILE
    if not path.is_file() or not (run_dir / "last.pt").is_file():
        return None
    data = read_json_file(path, "run record")
    return data if isinstance(data, dict) and data.get("status") == "trained" else None


def ensure_trained(plan: RunPlan, runtime: Runtime) -> tuple[dict, bool]:
    """Train ``plan`` (or continue it from ``last.pt``) unless it finished; its run.json."""
    from ..engine.distributed import context_from_env, on_main
    from ..engine.train import train

    ctx = context_from_env()
    done = on_main(ctx, read_run_status, plan.dir)
    if done is not None:
        return done, False
    cfg = runtime.apply(plan.train)
    t0 = time.time()
    result = train(cfg, resume=True)  # every rank of a torchrun job
    record = {"name": plan.name, "status": "trained", **plan.info,
              "epochs": result.epochs_done, "iterations": result.iterations,
              "checkpoint": "last.pt", "train_seconds_this_session": round(time.time() - t0, 1),
              "final_loss": (result.history[-1].get("loss") if result.history else None)}
    return on_main(ctx, _write_run_record, plan.dir, record), True


def _write_run_record(run_dir: Path, record: dict) -> dict:
    from rawsight_format.jsonio import write_report_json

    write_report_json(run_dir / RUN_FILE, record)
    return record


def evaluation_done(eval_dir: Path, checkpoint: Path, data: Sequence[str]) -> dict | None:
    """The kept ``metrics.json`` when it is complete and for this checkpoint and data."""
    path = eval_dir / "metrics.json"
    if not path.is_file() or not (eval_dir / "precision_recall.png").is_file():
        return None
    m = read_json_file(path, "metrics file")
    if not isinstance(m, dict) or "overall" not in m:
        return None
    if m.get("data") != [str(s) for s in data] or \
            Path(str(m.get("checkpoint", ""))).resolve() != checkpoint.resolve():
        return None
    return m


def evaluate_checkpoint(checkpoint: Path, data: Sequence[str], eval_dir: Path, *,
                        runtime: Runtime, batch: int = 4, model=None, extra: Mapping | None = None,
                        fill_policy: str = "error", desc: str = "evaluate") -> dict:
    """Evaluate ``checkpoint`` on ``data`` into ``eval_dir`` (metrics.json + plot) unless an
    evaluation of it is kept there. ``model``: the loaded model, to skip reloading."""
    from ..checkpoint import load_checkpoint, model_from_checkpoint
    from ..data.spec import build_dataset
    from ..device import resolve_device
    from ..engine.distributed import context_from_env, gathered_inference, on_main
    from ..engine.evaluate import score_detections

    ctx = context_from_env()
    kept = on_main(ctx, evaluation_done, eval_dir, checkpoint, data)
    if kept is not None:
        return kept
    device = resolve_device(runtime.device)
    ckpt = None
    if model is None:
        ckpt = load_checkpoint(checkpoint)
        model = model_from_checkpoint(ckpt, device=device)
    dataset, _, mix = build_dataset(list(data), model.representation, fill_policy=fill_policy)
    info = {"checkpoint": str(checkpoint), "model": model.kind,
            "representation": model.representation, "backbone": model.config["backbone"],
            "epoch": ckpt.get("epoch") if ckpt else None, "data": [str(s) for s in data],
            "mix": mix}
    info.update(extra or {})
    # one process: plain inference; torchrun: each rank's share, gathered on rank 0
    found = gathered_inference(model, dataset, ctx, device=device, batch_size=batch,
                               workers=runtime.workers, progress=runtime.progress and ctx.is_main)
    return on_main(ctx, lambda: score_detections(*found, out_dir=eval_dir, extra=info))


def run_lock(plan: RunPlan):
    """The lock a process holds while it trains or evaluates ``plan`` (a file beside the run
    folder), so that several processes can work through one experiment side by side."""
    from filelock import FileLock

    plan.dir.parent.mkdir(parents=True, exist_ok=True)
    return FileLock(str(plan.dir.parent / f".{plan.name}.lock"), timeout=0)


def _run_plan(plan: RunPlan, runtime: Runtime, head: str) -> RunOutcome:
    """Train (or keep) and evaluate one plan; a non-finite loss is a failed outcome."""
    from ..engine.train import NonFiniteLossError

    try:
        kept = read_run_status(plan.dir)
        if kept is None:
            state = "continuing from last.pt" if (plan.dir / "last.pt").exists() else "training"
            say(f"{head}: {state} ({plan.train.epochs} epoch"
                f"{'s' if plan.train.epochs != 1 else ''} on "
                f"{', '.join(plan.train.data)})", runtime.progress)
        run, trained = ensure_trained(plan, runtime)
        ckpt = plan.dir / run.get("checkpoint", "last.pt")
        metrics = evaluate_checkpoint(ckpt, plan.test, plan.eval_dir, runtime=runtime,
                                      batch=plan.eval_batch, fill_policy=plan.train.fill_policy,
                                      extra={"experiment_run": plan.name, **plan.info})
        o = metrics["overall"]
        say(f"{head}: {'trained, ' if trained else 'kept, '}mAP@0.5 {_f(o['map_50'])}, "
            f"mAP@0.75 {_f(o['map_75'])}, mAP@[.5:.95] {_f(o['map'])} on "
            f"{', '.join(plan.test)}", runtime.progress)
        return RunOutcome(plan, "done", metrics=metrics, run=run, trained_now=trained)
    except NonFiniteLossError as exc:
        say(f"{head}: FAILED: {exc}", runtime.progress)
        return RunOutcome(plan, "failed", error=str(exc))


def finished_outcome(plan: RunPlan, head: str, progress: bool = True) -> RunOutcome:
    """The outcome of a run as it is on disk, training and evaluating nothing: ``done`` when
    it finished training and its evaluation on the plan's test data is kept, else
    ``skipped`` ("not finished")."""
    run = read_run_status(plan.dir)
    metrics = None
    if run is not None:
        metrics = evaluation_done(plan.eval_dir, plan.dir / run.get("checkpoint", "last.pt"),
                                  plan.test)
    if metrics is None:
        say(f"{head}: not finished yet (left out of the tables)", progress)
        return RunOutcome(plan, "skipped", error="not finished yet")
    say(f"{head}: finished, mAP@0.5 {_f(metrics['overall']['map_50'])}", progress)
    return RunOutcome(plan, "done", metrics=metrics, run=run)


def _try_plan(plan: RunPlan, runtime: Runtime, head: str) -> RunOutcome | None:
    """``_run_plan`` under the plan's lock; ``None`` when another process holds it. Under
    ``torchrun`` rank 0 takes the lock and every rank follows its decision."""
    from filelock import Timeout

    from ..engine.distributed import broadcast, context_from_env

    ctx = context_from_env()
    lock = run_lock(plan) if ctx.is_main else None
    got = True
    if lock is not None:
        try:
            lock.acquire()
        except Timeout:
            got = False
    if not broadcast(got, ctx):
        return None
    try:
        return _run_plan(plan, runtime, head)
    finally:
        if lock is not None:
            lock.release()


def execute(plans: Sequence[RunPlan], runtime: Runtime, *, title: str) -> list[RunOutcome]:
    """Train and evaluate every plan in order, keeping what is finished.

    A run whose loss turns non-finite is reported and the others go on (its ``last.pt`` of
    the last good epoch stays; rerunning retries it). A run another process is working on
    (its lock is held) is passed over and looked at again at the end, so two processes
    started on one experiment share its runs; the one that finishes last has them all.
    With ``runtime.report_only`` nothing is trained or evaluated: the outcomes are what
    the runs' folders hold (:func:`finished_outcome`).

    Under ``torchrun`` (inside :func:`experiment_job`) all ranks go through the plans
    together: each run is trained data-parallel and evaluated with gathered detections,
    and every decision (lock, kept run, kept evaluation) is rank 0's, broadcast.
    """
    n = len(plans)
    if runtime.report_only:
        return [finished_outcome(plan, f"[{title} {k}/{n}] {plan.name}", runtime.progress)
                for k, plan in enumerate(plans, 1)]
    outcomes: dict[str, RunOutcome] = {}
    busy: list[tuple[RunPlan, str]] = []
    for k, plan in enumerate(plans, 1):
        head = f"[{title} {k}/{n}] {plan.name}"
        if plan.after is not None and plan.after in outcomes \
                and outcomes[plan.after].status != "done":
            out = RunOutcome(plan, "skipped", error=f"needs {plan.after}, which did not finish")
            say(f"{head}: skipped ({out.error})", runtime.progress)
            outcomes[plan.name] = out
            continue
        out = _try_plan(plan, runtime, head)
        if out is None:
            say(f"{head}: another process is on it; looking again at the end", runtime.progress)
            busy.append((plan, head))
            out = RunOutcome(plan, "skipped", error="another process was working on it")
        outcomes[plan.name] = out
    for plan, head in busy:
        again = _try_plan(plan, runtime, head)
        if again is not None:
            outcomes[plan.name] = again
    return [outcomes[p.name] for p in plans]


def _f(v) -> str:
    return "-" if v is None else f"{v:.4f}"


def finite_or_none(v) -> float | None:
    return None if v is None or not math.isfinite(float(v)) else float(v)


__all__ = ["EXPERIMENT_FILE", "RunPlan", "RunOutcome", "Runtime", "apply_overrides",
           "check_recipe", "check_specs", "check_data", "evaluate_checkpoint", "execute",
           "parse_set", "prepare_experiment_folder", "read_experiment", "read_run_status",
           "dump_yaml", "finished_outcome", "say", "experiment_job"]
