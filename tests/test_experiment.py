"""Experiments end to end on tiny data: table1, stress, mix; resume, --from, bad inputs,
and the benchmark definition (datasets/bench.yaml).

Everything uses the ``smoke`` preset (one epoch of a tiny MobileNet-v3 detector) on 48 x 64
frames; the numbers are meaningless, but every table value is checked against the
``metrics.json`` files of the runs it summarises. Torch runs on one thread here: two threads
on a CPU shared with other jobs run many times slower.
"""

from __future__ import annotations

import csv
import json
import shutil
import statistics
from pathlib import Path

import pytest
from fixtures_canonical import make_canonical_dataset

ROOT = Path(__file__).resolve().parents[1]
KINDS = ("rgb", "raw", "raw-cam")
CLASSES = ("all", "car", "person", "bicycle")
METRICS = ("map_50", "map_75", "map")


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def detector_cli(*argv) -> int:
    from detector.cli import main

    return main([str(a) for a in argv])


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def num(text: str):
    return None if text == "" else float(text)


def metrics_of(path) -> dict:
    return json.loads(Path(path).read_text())


def class_block(m: dict, cls: str) -> dict:
    return m["overall"] if cls == "all" else m["per_class"][cls]


def close(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


def is_png(path: Path) -> bool:
    return path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and \
        path.stat().st_size > 1000


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("data")
    return make_canonical_dataset(root / "synthetic", n=8, size=(48, 64), max_objects=3, seed=3)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    """A real (tiny) synth sweep: the same 3 scenes at ISO 100 and 1600."""
    from synth.cli import main

    out = tmp_path_factory.mktemp("sweep") / "iso-sweep"
    rc = main(["sweep", "--param", "iso", "--values", "100,1600", "--scenes", "3", "--out",
               str(out), "--width", "64", "--height", "48", "--spp", "2", "--seed", "5",
               "--config", str(ROOT / "scenes" / "street.yaml"), "--quiet"])
    assert rc == 0
    return out


@pytest.fixture(scope="module")
def table1_dir(tmp_path_factory, data) -> Path:
    out = tmp_path_factory.mktemp("t1") / "table1"
    rc = detector_cli("experiment", "table1", "--train", f"{data}#train", "--test",
                      f"{data}#test", "--out", out, "--preset", "smoke", "--seeds", 2, "--quiet")
    assert rc == 0
    return out


# --------------------------------------------------------------------------- table1


def test_table1_tables_hold_the_runs_metrics(table1_dir, data):
    from detector.experiment.table1 import PAPER_TABLE1

    exp = __import__("yaml").safe_load((table1_dir / "experiment.yaml").read_text())
    assert exp["experiment"] == "table1" and exp["seeds"] == [0, 1]
    assert exp["kinds"] == list(KINDS) and exp["preset"] == "smoke"
    metrics = {}
    for kind in KINDS:
        for seed in (0, 1):
            run = table1_dir / "runs" / f"{kind}-seed{seed}"
            cfg = __import__("yaml").safe_load((run / "config.yaml").read_text())
            assert cfg["train"]["model"] == kind and cfg["train"]["seed"] == seed
            assert cfg["train"]["epochs"] == exp["recipe"]["epochs"]
            assert cfg["train"]["backbone"] == exp["recipe"]["backbone"]
            assert cfg["model"]["representation"] == ("rgb" if kind == "rgb" else "mosaic")
            assert json.loads((run / "run.json").read_text())["status"] == "trained"
            metrics[kind, seed] = metrics_of(run / "eval" / "metrics.json")
            assert metrics[kind, seed]["data"] == [f"{data}#test"]
            assert is_png(run / "eval" / "precision_recall.png")

    runs = read_csv(table1_dir / "table1-runs.csv")
    assert len(runs) == len(KINDS) * 2 * len(CLASSES)
    for r in runs:
        m = class_block(metrics[r["kind"], int(r["seed"])], r["class"])
        for k in METRICS:
            assert close(num(r[k]), m[k]), (r, k)

    rows = read_csv(table1_dir / "table1.csv")
    assert list(rows[0]) == ["kind", "input", "model", "class", "n", "map_50_mean", "map_50_std",
                             "map_75_mean", "map_75_std", "map_mean", "map_std", "paper_map_50",
                             "paper_map_75", "paper_map", "objects"]
    assert [(r["kind"], r["class"]) for r in rows] == [(k, c) for k in KINDS for c in CLASSES]
    for r in rows:
        vals = [class_block(metrics[r["kind"], s], r["class"])["map"] for s in (0, 1)]
        for k in METRICS:
            v = [class_block(metrics[r["kind"], s], r["class"])[k] for s in (0, 1)]
            v = [x for x in v if x is not None]
            if not v:
                assert r[f"{k}_mean"] == "" and r[f"{k}_std"] == ""
                continue
            assert close(num(r[f"{k}_mean"]), statistics.mean(v))
            assert close(num(r[f"{k}_std"]), statistics.stdev(v)) if len(v) > 1 else \
                r[f"{k}_std"] == ""
            paper = PAPER_TABLE1[r["kind"]][k] if r["class"] == "all" else None
            assert num(r[f"paper_{k}"]) == paper
        assert int(r["n"]) == len([x for x in vals if x is not None])

    md = (table1_dir / "table1.md").read_text()
    for kind in KINDS:  # the markdown shows the same means and stds, to 4 digits
        v = [metrics[kind, s]["overall"]["map"] for s in (0, 1)]
        assert f"{statistics.mean(v):.4f} ± {statistics.stdev(v):.4f}" in md
    for a, b in (("raw", "rgb"), ("raw-cam", "raw")):
        d = [metrics[a, s]["overall"]["map"] - metrics[b, s]["overall"]["map"] for s in (0, 1)]
        assert f"| {a} - {b} | " in md and f"{statistics.mean(d):+.4f} ± " in md
    assert "0.4345" in md and "0.3938" in md and "0.4104" in md  # the paper's, for reference
    assert "## Per class" in md and "bicycle" in md
    assert is_png(table1_dir / "table1.png")


def test_table1_resume_keeps_finished_runs_and_redoes_lost_ones(table1_dir, data):
    keep = table1_dir / "runs" / "raw-seed1"
    lost_eval = table1_dir / "runs" / "raw-cam-seed0"   # killed after training, before eval
    lost_run = table1_dir / "runs" / "rgb-seed1"         # killed in its first epoch
    kept_times = {p: p.stat().st_mtime_ns for p in (keep / "last.pt",
                                                   keep / "eval" / "metrics.json",
                                                   lost_eval / "last.pt")}
    before_eval = metrics_of(lost_eval / "eval" / "metrics.json")["overall"]
    before_run = metrics_of(lost_run / "eval" / "metrics.json")["overall"]
    (lost_eval / "run.json").unlink()
    shutil.rmtree(lost_eval / "eval")
    shutil.rmtree(lost_run)
    (table1_dir / "table1.csv").unlink()
    rc = detector_cli("experiment", "table1", "--train", f"{data}#train", "--test",
                      f"{data}#test", "--out", table1_dir, "--preset", "smoke", "--seeds", 2,
                      "--quiet")
    assert rc == 0
    for p, t in kept_times.items():  # finished work untouched
        assert p.stat().st_mtime_ns == t, p
    # the lost evaluation and the lost run are done again, to the same numbers (same seed)
    assert metrics_of(lost_eval / "eval" / "metrics.json")["overall"] == before_eval
    assert metrics_of(lost_run / "eval" / "metrics.json")["overall"] == before_run
    assert (table1_dir / "table1.csv").is_file()


def test_two_processes_share_an_experiment_and_skip_a_run_being_worked_on(tmp_path, data):
    """A run whose lock another process holds is passed over (and retried at the end); once
    the lock is free, a rerun trains it, so two `table1` commands can share the CPU."""
    import subprocess
    import sys

    from detector.experiment.runner import Runtime, prepare_experiment_folder
    from detector.experiment.table1 import make_config, run_table1

    out = tmp_path / "shared"
    cfg = make_config([f"{data}#train"], [f"{data}#test"], preset="smoke", seeds=2,
                      kinds=["raw"])
    prepare_experiment_folder(out, cfg.to_dict())
    lock = out / "runs" / ".raw-seed1.lock"
    lock.parent.mkdir(parents=True)
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from filelock import FileLock; "
         f"l = FileLock({str(lock)!r}); l.acquire(); print('held', flush=True); "
         "sys.stdin.read()"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        result = run_table1(cfg, out, Runtime(progress=False))
        status = {o.plan.name: o.status for o in result.outcomes}
        assert status == {"raw-seed0": "done", "raw-seed1": "skipped"}
        assert not (out / "runs" / "raw-seed1" / "last.pt").exists()
        assert result.summary["kinds"]["raw"]["seeds"] == [0]
        # --report-only: tables from the finished run, nothing trained, the lock not needed
        report = run_table1(cfg, out, Runtime(progress=False, report_only=True))
        assert {o.plan.name: o.status for o in report.outcomes} == status
        assert report.outcomes[1].error == "not finished yet"
        assert not (out / "runs" / "raw-seed1" / "last.pt").exists()
        assert report.summary["kinds"]["raw"]["runs"] == ["raw-seed0"]
        assert (out / "table1.md").is_file()
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    result = run_table1(cfg, out, Runtime(progress=False))
    assert {o.status for o in result.outcomes} == {"done"}
    assert result.summary["kinds"]["raw"]["seeds"] == [0, 1]


def test_from_reruns_exactly_and_a_killed_run_continues(tmp_path, data, monkeypatch):
    import torch

    import detector.engine.train as train_mod

    a = tmp_path / "a"
    rc = detector_cli("experiment", "table1", "--train", f"{data}#train", "--test",
                      f"{data}#test", "--out", a, "--preset", "smoke", "--seeds", 1, "--kinds",
                      "raw-cam", "--set", "epochs=2", "--set", "lr=0.002", "--quiet")
    assert rc == 0

    original = train_mod.train

    class Kill(train_mod.Hooks):
        def on_epoch_end(self, epoch, record):
            raise KeyboardInterrupt  # as if Ctrl-C after the first epoch's checkpoint

    monkeypatch.setattr(train_mod, "train", lambda cfg, **kw: original(cfg, hooks=Kill(), **kw))
    b = tmp_path / "b"
    assert detector_cli("experiment", "table1", "--from", a, "--out", b, "--quiet") == 130
    run_b = b / "runs" / "raw-cam-seed0"
    assert torch.load(run_b / "last.pt", weights_only=True)["epoch"] == 1
    assert not (run_b / "run.json").exists()
    monkeypatch.setattr(train_mod, "train", original)
    assert detector_cli("experiment", "table1", "--from", b, "--quiet") == 0  # continues b

    ya, yb = (__import__("yaml").safe_load((d / "experiment.yaml").read_text())
              for d in (a, b))
    ya.pop("created_by"), yb.pop("created_by")
    assert ya == yb and ya["recipe"]["epochs"] == 2 and ya["overrides"] == {"epochs": 2,
                                                                            "lr": 0.002}
    run_a = a / "runs" / "raw-cam-seed0"
    sa = torch.load(run_a / "last.pt", weights_only=True)["state_dict"]
    sb = torch.load(run_b / "last.pt", weights_only=True)["state_dict"]
    assert sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)
    ma, mb = (metrics_of(r / "eval" / "metrics.json") for r in (run_a, run_b))
    assert ma["overall"] == mb["overall"] and ma["per_class"] == mb["per_class"]


# --------------------------------------------------------------------------- stress


def test_stress_over_a_synth_sweep(table1_dir, sweep, tmp_path):
    out = tmp_path / "stress"
    rc = detector_cli("experiment", "stress", "--runs", table1_dir, "--sweep", sweep, "--out",
                      out, "--quiet")
    assert rc == 0
    sweep_json = json.loads((sweep / "sweep.json").read_text())
    runs = read_csv(out / "stress-runs.csv")
    assert len(runs) == len(KINDS) * 2 * len(sweep_json["values"])
    assert {float(r["value"]) for r in runs} == {float(v) for v in sweep_json["values"]}
    for r in runs:
        m = metrics_of(r["metrics_file"])
        assert m["value"] == float(r["value"]) and m["param"] == "iso"
        assert m["data"] == [r["dataset"]] and Path(r["dataset"]).parent == sweep
        assert m["overall"]["images"] == 3
        for k in METRICS:
            assert close(num(r[k]), m["overall"][k])
    rows = read_csv(out / "stress.csv")
    assert len(rows) == len(KINDS) * len(sweep_json["values"])
    for row in rows:
        mine = [r for r in runs if r["kind"] == row["kind"] and r["value"] == row["value"]]
        assert sorted(int(r["seed"]) for r in mine) == [0, 1] and row["n"] == "2"
        v = [num(r["map"]) for r in mine]
        assert close(num(row["map_mean"]), statistics.mean(v))
        assert close(num(row["map_std"]), statistics.stdev(v))
    assert is_png(out / "stress-iso.png")
    # the report's table: one line per ISO value with every kind's mAP mean ± std over seeds
    md_lines = (out / "stress.md").read_text().splitlines()
    assert any(ln.startswith("## iso (") for ln in md_lines)
    for value in sweep_json["values"]:
        line = next(ln for ln in md_lines if ln.startswith(f"| {float(value):g} |"))
        assert line.count("±") == 2 * len(KINDS)
        for kind in KINDS:
            v = [num(r["map"]) for r in runs if r["kind"] == kind and float(r["value"]) == value]
            assert f"{statistics.mean(v):.4f} ± {statistics.stdev(v):.4f}" in line, (kind, line)
    # a rerun keeps every evaluation
    times = {r["metrics_file"]: Path(r["metrics_file"]).stat().st_mtime_ns for r in runs}
    assert detector_cli("experiment", "stress", "--from", out, "--quiet") == 0
    assert all(Path(p).stat().st_mtime_ns == t for p, t in times.items())


def test_stress_refuses_unfinished_runs_and_non_sweeps(table1_dir, sweep, tmp_path, capsys):
    import torch

    half = tmp_path / "half" / "raw-seed0"
    half.mkdir(parents=True)
    ckpt = torch.load(table1_dir / "runs" / "raw-seed0" / "last.pt", weights_only=True)
    ckpt["train_config"]["epochs"] = 5  # epoch 1 of 5: training stopped midway
    torch.save(ckpt, half / "last.pt")
    assert detector_cli("experiment", "stress", "--runs", half, "--sweep", sweep, "--out",
                        tmp_path / "o1", "--quiet") == 2
    assert "training has not finished (epoch 1 of 5)" in capsys.readouterr().err
    assert detector_cli("experiment", "stress", "--runs", table1_dir, "--sweep", table1_dir,
                        "--out", tmp_path / "o2", "--quiet") == 2
    assert "not a synth sweep folder (no sweep.json" in capsys.readouterr().err
    assert detector_cli("experiment", "stress", "--runs", tmp_path / "nowhere", "--sweep",
                        sweep, "--out", tmp_path / "o3", "--quiet") == 2
    assert "no such folder" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert detector_cli("experiment", "stress", "--runs", empty, "--sweep", sweep, "--out",
                        tmp_path / "o4", "--quiet") == 2
    assert "no trained runs there" in capsys.readouterr().err


# --------------------------------------------------------------------------- mix


def test_mix_shares_and_finetuning(tmp_path, data, monkeypatch):
    import torch

    import detector.engine.train as train_module
    from detector.checkpoint import load_checkpoint

    # the weights each run starts training from, by run folder
    first_weights, current = {}, {}
    train, prepare_model = train_module.train, train_module.prepare_model

    def recording_train(cfg, *args, **kwargs):
        current["run"] = Path(cfg.out).name
        return train(cfg, *args, **kwargs)

    def recording_prepare_model(model, *args, **kwargs):
        first_weights[current["run"]] = {k: v.detach().clone() for k, v in model.state_dict().items()}
        return prepare_model(model, *args, **kwargs)

    monkeypatch.setattr(train_module, "train", recording_train)
    monkeypatch.setattr(train_module, "prepare_model", recording_prepare_model)
    real = make_canonical_dataset(tmp_path / "real", n=8, size=(48, 64), source="pascalraw",
                                  raw_format="npy", seed=11)
    out = tmp_path / "mix"
    rc = detector_cli("experiment", "mix", "--real", f"pascalraw:{real}", "--synth",
                      f"synth:{data}#train", "--out", out, "--preset", "smoke", "--shares",
                      "0,50", "--quiet")
    assert rc == 0
    # fine-tuning starts from the pre-trained model's final weights, exactly
    pretrained = load_checkpoint(out / "runs" / "pretrain-seed0" / "last.pt")["state_dict"]
    start = first_weights["finetune-seed0"]
    assert set(start) == set(pretrained)
    assert all(torch.equal(start[k], pretrained[k]) for k in pretrained)
    # (the pre-training moved its own first weights: the equality is not a shared init)
    assert not all(torch.equal(first_weights["pretrain-seed0"][k], pretrained[k])
                   for k in pretrained)
    runs = {r["run"]: r for r in read_csv(out / "mix-runs.csv")}
    assert set(runs) == {"share-00-seed0", "share-50-seed0", "pretrain-seed0", "finetune-seed0"}
    for name, r in runs.items():
        m = metrics_of(out / "runs" / name / "eval" / "metrics.json")
        assert m["data"] == [f"pascalraw:{real}#test"]  # all on the real test split
        for k in METRICS:
            assert close(num(r[k]), m["overall"][k])
    # equal budgets: the 50 % mix draws as many samples per epoch as the real-only run
    it = {n: json.loads((out / "runs" / n / "run.json").read_text())["iterations"]
          for n in runs}
    assert it["share-50-seed0"] == it["share-00-seed0"] == it["finetune-seed0"]
    mixrec = json.loads((out / "runs" / "share-50-seed0" / "data_mix.json").read_text())
    assert [d["probability"] for d in mixrec["datasets"]] == [0.5, 0.5]
    assert [d["source"] for d in mixrec["datasets"]] == ["pascalraw", "synth"]
    ft = __import__("yaml").safe_load((out / "runs" / "finetune-seed0" / "config.yaml")
                                      .read_text())
    assert Path(ft["train"]["init_checkpoint"]) == out / "runs" / "pretrain-seed0" / "last.pt"
    pre = __import__("yaml").safe_load((out / "runs" / "pretrain-seed0" / "config.yaml")
                                       .read_text())
    assert ft["model"] == pre["model"]  # fine-tuned from the pre-trained model as it was
    arms = read_csv(out / "mix.csv")
    assert [a["arm"] for a in arms] == ["share-00", "share-50", "pretrain", "finetune"]
    for a in arms:
        r = next(r for r in runs.values() if r["arm"] == a["arm"])
        assert close(num(a["map_mean"]), num(r["map"])) and a["map_std"] == ""
    assert "50 % synthetic" in (out / "mix.md").read_text()
    assert is_png(out / "mix.png")


# --------------------------------------------------------------------------- bad input


def test_bad_inputs_give_one_clear_sentence(tmp_path, data, table1_dir, capsys):
    def fails(*argv, says):
        assert detector_cli("experiment", *argv) == 2
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, err

    base = ("table1", "--test", f"{data}#test", "--preset", "smoke", "--quiet")
    fails(*base, "--train", tmp_path / "missing", "--out", tmp_path / "x",
          says="is not a dataset folder")
    fails(*base, "--train", f"{data}#train@-1", "--out", tmp_path / "x",
          says="weight must be a positive number")
    fails(*base, "--train", f"{data}#nosuchsplit", "--out", tmp_path / "x",
          says="no such split file")
    fails(*base, "--train", f"{data}#train", "--out", tmp_path / "x", "--set", "learning=1",
          says="unknown recipe setting 'learning'")
    fails(*base, "--train", f"{data}#train", "--out", tmp_path / "x", "--set", "lr=-1",
          says="--lr must be a positive number")
    fails(*base, "--train", f"{data}#train", "--out", tmp_path / "x", "--set",
          "model_options.no_such_knob=3", says="no_such_knob")
    fails(*base, "--train", f"{data}#train", "--out", tmp_path / "x", "--kinds", "rgb,lidar",
          says="--kinds: choose among rgb, raw, raw-cam")
    fails("table1", "--from", table1_dir, "--train", f"{data}#train", says="drop --train")
    fails("table1", "--from", tmp_path, says="not an experiment folder (no experiment.yaml)")
    fails("mix", "--from", table1_dir, says="a 'table1' experiment, not 'mix'")
    # the same folder with another recipe is another experiment
    fails(*base, "--train", f"{data}#train", "--out", table1_dir, "--seeds", 2, "--set",
          "lr=0.1", says="holds another table1 experiment (differs in overrides.lr, recipe.lr)")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    fails(*base, "--train", f"{data}#train", "--out", busy,
          says="not empty and holds no experiment.yaml")
    fails("mix", "--real", data, "--synth", f"{data}@0.5", "--out", tmp_path / "m",
          "--preset", "smoke", says="the experiment sets the weights itself")
    fails("mix", "--real", f"{data}#train", "--synth", data, "--test", f"{data}#train",
          "--out", tmp_path / "m", "--preset", "smoke", says="the same items as --real")
    fails("mix", "--real", data, "--synth", data, "--shares", "0,100", "--out",
          tmp_path / "m", "--preset", "smoke", says="--shares must be distinct percentages")


def test_set_overrides_and_presets_validate():
    from detector.errors import InputError
    from detector.experiment.presets import PRESETS, kind_train_fields
    from detector.experiment.runner import apply_overrides, check_recipe, parse_set

    for p in PRESETS.values():  # every preset builds a valid run and model of every kind
        check_recipe(p.recipe, KINDS)
    paper = PRESETS["paper"].recipe
    assert (paper["epochs"], paper["batch"], paper["lr"], paper["backbone"],
            paper["raw_representation"]) == (500, 4, 0.002, "resnet50", "mosaic")
    r = apply_overrides(PRESETS["cpu-small"].recipe,
                        parse_set(["gate=film", "model_options.box_head_width=512",
                                   "raw_representation=packed"]))
    assert r["gate"] == "film" and r["model_options"]["box_head_width"] == 512
    assert r["model_options"]["box_batch_size_per_image"] == 64  # the rest kept
    assert kind_train_fields(r, "raw")["representation"] == "packed"
    assert kind_train_fields(r, "rgb")["representation"] == "rgb"
    # raw_model_options reach the raw kinds only (an rgb model refuses a level percentile)
    levels = {k: kind_train_fields(r, k)["model_options"].get("input_level_percentile")
              for k in KINDS}
    assert levels == {k: (None if k == "rgb" else 99.0) for k in KINDS}
    off = apply_overrides(r, parse_set(["raw_model_options.input_level_percentile=null"]))
    assert kind_train_fields(off, "raw")["model_options"]["input_level_percentile"] is None
    check_recipe(off, KINDS)
    with pytest.raises(InputError, match="rgb model"):
        check_recipe(apply_overrides(r, {"model_options.input_level_percentile": 99.0}), ["rgb"])
    with pytest.raises(InputError, match="KEY=VALUE"):
        parse_set(["lr"])
    with pytest.raises(InputError, match="only model_options.NAME"):
        apply_overrides(paper, {"lr.x": 1})
    with pytest.raises(InputError, match="raw_representation must be mosaic or packed"):
        check_recipe(apply_overrides(paper, {"raw_representation": "rgb"}), ["raw"])


# --------------------------------------------------------------------------- benchmark


def test_benchmark_definition_spans_the_camera_settings():
    """datasets/bench.yaml + bench-camera.yaml: the exposure program's settings over 80
    sampled scenes (no rendering) cover ISO 100-6400, 1/4000-1/8 s, f/1.8-f/16, day to night,
    and the README recipe uses the seeds and sizes of the `benchmark:` section."""
    import yaml

    from synth.dataset.item import STREAM_EXPOSURE, build_job, sample_item_scene, stream_rng
    from synth.sensor.exposure import (
        choose_exposure,
        incident_equivalent_luminance,
        scene_illuminance_lux,
    )

    cfg_path = ROOT / "datasets" / "bench.yaml"
    bench = yaml.safe_load(cfg_path.read_text())["benchmark"]
    w, h, spp = bench["sizes"]["cpu-small"]
    job = build_job(sensor=str(ROOT / bench["sensor"]), config_path=cfg_path, width=w,
                    height=h, spp=spp, seed=bench["train_test"]["seed"])
    iso, t, f, kinds = [], [], [], set()
    for i in range(80):
        seed, scene = sample_item_scene(job, i)
        cam = scene.camera
        lum = incident_equivalent_luminance(scene_illuminance_lux(scene),
                                            job.exposure.meter_calibration_k)
        c = choose_exposure(job.exposure, job.profile, focal_length_mm=cam.focal_length_mm,
                            scene_f_number=cam.f_number, scene_exposure_time_s=cam.exposure_time_s,
                            rng=stream_rng(seed, STREAM_EXPOSURE), metered_luminance_cd_m2=lum)
        iso.append(c.iso)
        t.append(c.exposure_time_s)
        f.append(c.f_number)
        kinds.add(scene.lighting.kind)
    assert 100 <= min(iso) <= 125 and 3200 <= max(iso) <= 6400
    assert 1 / 4000 <= min(t) <= 1 / 1000 and 1 / 30 <= max(t) <= 1 / 8
    assert 1.8 <= min(f) <= 2.0 and 11 <= max(f) <= 16
    assert {"sunsky", "night"} <= kinds
    assert len(set(iso)) >= 8 and len(set(t)) >= 10 and len(set(f)) >= 8  # widely spread
    readme = (ROOT / "datasets" / "README.md").read_text()
    assert "--config datasets/bench.yaml" in readme and f"--sensor {bench['sensor']}" in readme
    assert f"--n {bench['train_test']['scenes']}" in readme
    assert f"--captures-per-scene {bench['train_test']['captures_per_scene']}" in readme
    assert f"--seed {bench['train_test']['seed']}" in readme
    assert f"--seed {bench['sweeps']['seed']}" in readme
    assert f"--scenes {bench['sweeps']['scenes']}" in readme
    assert f"--width {w} --height {h} --spp {spp}" in readme
