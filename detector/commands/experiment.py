"""``detector experiment table1|stress|mix|curve``: the paper's Table I, sweep stress tests,
real + synthetic mixes, and learning curves, one command each (see :mod:`detector.experiment`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..device import add_device_argument
from ..errors import InputError
from ..model.kinds import DEFAULT_KIND, MODEL_KINDS


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v} is not a positive integer")
    return v


def _runtime_args(p: argparse.ArgumentParser) -> None:
    add_device_argument(p)
    p.add_argument("--workers", type=int, default=0,
                   help="data loader workers per run (default 0: in-process)")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="torch CPU threads (default: torch's, one per core); use 1 when other "
                        "jobs share the CPU (2 threads then run many times slower)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def _report_only_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--report-only", action="store_true",
                   help="train and evaluate nothing: write the tables from the runs that "
                        "have finished (the others are listed as not finished), e.g. while "
                        "other processes still work through the experiment")


def _recipe_args(p: argparse.ArgumentParser, default_seeds: int) -> None:
    from ..experiment.presets import PRESETS

    p.add_argument("--preset", default=None, choices=sorted(PRESETS),
                   help="training recipe (default cpu-small): "
                        + "; ".join(f"{k}: {v.description}" for k, v in sorted(PRESETS.items())))
    p.add_argument("--seeds", type=_positive_int, default=None,
                   help=f"runs per arm, seeds 0..N-1 (default {default_seeds})")
    p.add_argument("--set", dest="overrides", action="append", default=None,
                   metavar="KEY=VALUE",
                   help="override a recipe setting, e.g. --set lr=0.005 --set gate=film "
                        "--set model_options.box_head_width=512 --set raw_representation=mosaic "
                        "(repeatable; recorded in experiment.yaml)")
    p.add_argument("--from", dest="from_dir", default=None, metavar="DIR",
                   help="rerun the experiment recorded in DIR/experiment.yaml exactly (into "
                        "--out, default DIR itself: continue it)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "experiment",
        help="controlled experiments: table1 (rgb vs raw vs raw-cam), stress (sweeps), mix "
             "(real + synthetic)",
        description="Controlled experiments, one command each; every experiment folder holds "
                    "experiment.yaml (rerun with --from DIR) and resumes where it stopped.")
    esub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT")
    esub.required = True

    t = esub.add_parser(
        "table1", help="the paper's Table I: rgb, raw and raw-cam, one recipe, same data",
        description="Train rgb, raw and raw-cam with one recipe on --train (one run per seed), "
                    "evaluate each on --test, and write table1.md / table1.csv / "
                    "table1-runs.csv / table1.png (mAP@0.5, mAP@0.75, mAP@[.5:.95], mean and "
                    "std over seeds, the paper's numbers beside them, per class). Rerunning "
                    "keeps finished runs and continues interrupted ones.")
    t.add_argument("--train", nargs="+", metavar="SPEC", default=None,
                   help="training data: [KIND:]PATH[#SPLIT][@WEIGHT] ..., e.g. "
                        "datasets/bench#train")
    t.add_argument("--test", nargs="+", metavar="SPEC", default=None,
                   help="test data, e.g. datasets/bench#test")
    t.add_argument("--out", default=None, metavar="DIR", help="experiment folder")
    t.add_argument("--kinds", default=None,
                   help=f"comma-separated model kinds (default {','.join(MODEL_KINDS)})")
    _recipe_args(t, 3)
    _runtime_args(t)
    _report_only_arg(t)
    t.set_defaults(func=run_table1)

    s = esub.add_parser(
        "stress", help="evaluate trained runs on every value of synth sweeps; mAP vs setting",
        description="Evaluate each finished run under --runs on every value dataset of each "
                    "--sweep (synth sweep folders), and write stress.csv, stress-runs.csv, "
                    "stress.md and stress-<param>.png (mAP@[.5:.95] against the setting, one "
                    "line per model kind, error bars over seeds).")
    s.add_argument("--runs", nargs="+", default=None, metavar="DIR",
                   help="table1 experiment folders, run folders, or folders of run folders")
    s.add_argument("--sweep", nargs="+", default=None, metavar="DIR",
                   help="synth sweep folders (holding sweep.json)")
    s.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default: FIRST_RUNS_DIR/stress)")
    s.add_argument("--split", default=None,
                   help="evaluate only this split of each value's dataset (default all items)")
    s.add_argument("--batch", type=_positive_int, default=None,
                   help="images per forward pass (default 4)")
    s.add_argument("--from", dest="from_dir", default=None, metavar="DIR",
                   help="rerun the stress test recorded in DIR/experiment.yaml")
    _runtime_args(s)
    s.set_defaults(func=run_stress)

    m = esub.add_parser(
        "mix", help="real + synthetic: synthetic shares 0-75 %% and pre-training + fine-tuning",
        description="Train the same model on --real with synthetic shares of the samples "
                    "(--shares, default 0,25,50,75 %%), and on --synth only then fine-tuned on "
                    "--real; evaluate all on the real test split; mix.md, mix.csv, "
                    "mix-runs.csv, mix.png.")
    m.add_argument("--real", default=None, metavar="SPEC",
                   help="real training data, e.g. pascalraw:datasets/pascalraw#train (no "
                        "#SPLIT: #train)")
    m.add_argument("--synth", nargs="+", default=None, metavar="SPEC",
                   help="synthetic training data, e.g. synth:datasets/bench#train")
    m.add_argument("--test", nargs="+", default=None, metavar="SPEC",
                   help="test data (default: the real data's #test split)")
    m.add_argument("--out", default=None, metavar="DIR", help="experiment folder")
    m.add_argument("--model", choices=MODEL_KINDS, default=None,
                   help=f"model kind (default {DEFAULT_KIND})")
    m.add_argument("--shares", default=None,
                   help="synthetic shares in percent (default 0,25,50,75)")
    m.add_argument("--no-finetune", dest="finetune", action="store_const", const=False,
                   default=None, help="skip the pre-train + fine-tune arm")
    _recipe_args(m, 1)
    _runtime_args(m)
    _report_only_arg(m)
    m.set_defaults(func=run_mix)

    c = esub.add_parser(
        "curve", help="learning curves: test mAP against SGD steps of training runs",
        description="Read the metrics.csv of training runs made with --val on a test split "
                    "and write curve.csv (kind, run, step, epoch, map_50, map_75, map, "
                    "seconds of training) and curve.png into --out. Runs may still be going.")
    c.add_argument("--run", dest="runs", action="append", required=True, metavar="KIND=DIR",
                   help="a run folder and its label, e.g. raw=runs/curve-raw (repeatable)")
    c.add_argument("--out", required=True, metavar="DIR", help="where curve.csv/png go")
    c.set_defaults(func=run_curve)


def _runtime(args):
    from ..experiment.runner import Runtime

    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    return Runtime(device=args.device, workers=args.workers, progress=not args.quiet,
                   report_only=getattr(args, "report_only", False))


def _is_main() -> bool:
    from ..engine.distributed import context_from_env

    return context_from_env().is_main


def _no_config_with_from(args, names: tuple[str, ...]) -> None:
    given = [n for n in names if getattr(args, n, None) is not None]
    if given:
        flags = ", ".join("--" + ("set" if n == "overrides" else n.replace("_", "-"))
                          for n in given)
        raise InputError(f"--from {args.from_dir} takes the whole experiment from its "
                         f"experiment.yaml; drop {flags}")


def _out_for_from(args) -> Path:
    return Path(args.out) if args.out else Path(args.from_dir)


def run_table1(args: argparse.Namespace) -> int:
    from ..experiment import table1
    from ..experiment.runner import parse_set

    if args.from_dir:
        _no_config_with_from(args, ("train", "test", "preset", "seeds", "kinds", "overrides"))
        cfg = table1.load_config(args.from_dir)
        out = _out_for_from(args)
    else:
        missing = [f"--{n}" for n in ("train", "test", "out") if getattr(args, n) is None]
        if missing:
            raise InputError(f"{', '.join(missing)} required (or --from DIR to rerun an "
                             "experiment)")
        kinds = [k.strip() for k in args.kinds.split(",")] if args.kinds else list(table1.KINDS)
        cfg = table1.make_config(args.train, args.test, preset=args.preset or "cpu-small",
                                 seeds=args.seeds or 3, kinds=kinds,
                                 overrides=parse_set(args.overrides))
        out = Path(args.out)
    _warn_size(cfg.preset, cfg.train)
    result = table1.run_table1(cfg, out, _runtime(args))
    if not _is_main():  # torchrun: rank 0 reports
        return 1 if result.failed else 0
    print(f"detector experiment table1: {out}: {len(result.outcomes) - len(result.failed)} of "
          f"{len(result.outcomes)} runs done")
    print(Path(result.files["md"]).read_text(encoding="utf-8").split("\n## ")[0].strip())
    print("wrote " + ", ".join(str(result.files[k]) for k in ("md", "csv", "runs_csv", "png")))
    if result.failed:
        for o in result.failed:
            print(f"  {o.plan.name}: {o.status}: {o.error}", file=sys.stderr)
        print("rerun the same command to retry them", file=sys.stderr)
        return 1
    return 0


def run_stress(args: argparse.Namespace) -> int:
    from ..experiment import stress

    if args.from_dir:
        _no_config_with_from(args, ("runs", "sweep", "split", "batch"))
        cfg = stress.load_config(args.from_dir)
        out = _out_for_from(args)
    else:
        missing = [f"--{n}" for n in ("runs", "sweep") if getattr(args, n) is None]
        if missing:
            raise InputError(f"{', '.join(missing)} required (or --from DIR)")
        cfg = stress.StressConfig(runs=list(args.runs), sweeps=list(args.sweep),
                                  split=args.split, batch=args.batch or 4)
        out = Path(args.out) if args.out else Path(args.runs[0]) / "stress"
    result = stress.run_stress(cfg, out, _runtime(args))
    if not _is_main():  # torchrun: rank 0 reports
        return 0
    pngs = [str(v) for k, v in result.files.items() if k.startswith("png:")]
    print(f"detector experiment stress: {out}: {len(result.run_rows)} evaluations "
          f"({len({r['run'] for r in result.run_rows})} runs x "
          f"{len({(r['sweep'], r['value']) for r in result.run_rows})} sweep values)")
    print(f"wrote {result.files['csv']}, {result.files['runs_csv']}, {result.files['md']}, "
          + ", ".join(pngs))
    return 0


def run_curve(args: argparse.Namespace) -> int:
    from ..experiment.curve import write_curve

    runs = {}
    for item in args.runs:
        kind, sep, path = item.partition("=")
        if not sep or not kind or not path:
            raise InputError(f"--run {item!r}: expected KIND=DIR, e.g. raw=runs/curve-raw")
        runs[kind] = path
    rows = write_curve(runs, args.out)
    for kind in runs:
        pts = [r for r in rows if r["kind"] == kind]
        if pts:
            last = pts[-1]
            print(f"{kind}: {len(pts)} points, last at step {last['step']} "
                  f"({last['seconds'] / 60:.1f} min of training): mAP@0.5 {last['map_50']:.3f}, "
                  f"mAP@[.5:.95] {last['map']:.3f}")
    print(f"detector experiment curve: wrote {Path(args.out) / 'curve.csv'} and "
          f"{Path(args.out) / 'curve.png'}")
    return 0


def run_mix(args: argparse.Namespace) -> int:
    from ..experiment import mix
    from ..experiment.runner import parse_set

    if args.from_dir:
        _no_config_with_from(args, ("real", "synth", "test", "model", "shares", "finetune",
                                    "preset", "seeds", "overrides"))
        cfg = mix.load_config(args.from_dir)
        out = _out_for_from(args)
    else:
        missing = [f"--{n}" for n in ("real", "synth", "out") if getattr(args, n) is None]
        if missing:
            raise InputError(f"{', '.join(missing)} required (or --from DIR)")
        cfg = mix.make_config(args.real, args.synth, test=args.test,
                              model=args.model or DEFAULT_KIND, preset=args.preset or "cpu-small",
                              seeds=args.seeds or 1,
                              shares=mix.parse_shares(args.shares) if args.shares
                              else mix.DEFAULT_SHARES,
                              finetune=True if args.finetune is None else args.finetune,
                              overrides=parse_set(args.overrides))
        out = Path(args.out)
    result = mix.run_mix(cfg, out, _runtime(args))
    if not _is_main():  # torchrun: rank 0 reports
        return 1 if result.failed else 0
    print(f"detector experiment mix: {out}: {len(result.outcomes) - len(result.failed)} of "
          f"{len(result.outcomes)} runs done")
    for a in result.arms:
        o = a["map"]
        print(f"  {a['title']:48s} mAP@[.5:.95] "
              + ("-" if o["mean"] is None else f"{o['mean']:.4f}")
              + ("" if o["std"] is None else f" ± {o['std']:.4f}"))
    print(f"wrote {result.files['md']}, {result.files['csv']}, {result.files['png']}")
    if result.failed:
        for o in result.failed:
            print(f"  {o.plan.name}: {o.status}: {o.error}", file=sys.stderr)
        return 1
    return 0


def _warn_size(preset_name: str, specs) -> None:
    """A note when the data's frame size is not the one the preset was sized for."""
    from rawsight_format.jsonio import read_json
    from ..data.spec import parse_data_spec
    from ..experiment.presets import PRESETS

    p = PRESETS.get(preset_name)
    if p is None or p.data_size is None:
        return
    try:
        s = parse_data_spec(specs[0])
        man = read_json(s.path / "manifest.json", "dataset manifest")
        meta = read_json(s.path / "meta" / f"{man['ids'][0]}.json", "meta file")
        size = (int(meta["width"]), int(meta["height"]))
    except Exception:  # the real checks come later with a clear error; this is only a note
        return
    if size != tuple(p.data_size):
        print(f"note: {s.path} has {size[0]} x {size[1]} frames; preset {p.name} was sized "
              f"for {p.data_size[0]} x {p.data_size[1]}", file=sys.stderr)
