"""torchrun training: 2 CPU processes (gloo) reach the weights of one process with the same
global batch, write their files from rank 0 alone, and resume."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from detector.checkpoint import load_checkpoint
from detector.cli import main
from detector.engine.distributed import DistContext, plan_epoch
from detector.engine.train import epoch_order

ROOT = Path(__file__).resolve().parents[1]
#: What distributed and single-process weights may differ by: the all-reduce sums the
#: ranks' gradients in another order than one process sums the images' (float rounding).
ATOL, RTOL = 1e-5, 1e-4


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    from fixtures_canonical import make_canonical_dataset

    return make_canonical_dataset(tmp_path_factory.mktemp("data") / "ds", n=8, size=(64, 64),
                                  seed=4)


def _args(data, out, epochs):
    # batch 3 on 8 items: global batches 3, 3, 2, so shares of 1 and 2 items (uneven) and 1+1;
    # 8 RoIs per image, which every 64 x 64 frame fills (the loss means then split exactly)
    return ["train", "--data", str(data), "--val", str(data), "--model", "raw-cam",
            "--backbone", "resnet18", "--epochs", str(epochs), "--batch", "3", "--lr", "0.005",
            "--warmup-iters", "2", "--lr-steps", "10", "--box-batch-size", "8",
            "--box-head-width", "64",
            "--rpn-batch-size", "32", "--seed", "7", "--out", str(out), "--quiet",
            "--device", "cpu", "--threads", "1"]


def _torchrun(args, nproc=2):
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", CUDA_VISIBLE_DEVICES="")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone",
           f"--nproc-per-node={nproc}", "-m", "detector", *args]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)


def _rows(run):
    with open(run / "metrics.csv") as f:
        return list(csv.DictReader(f))


def _max_diff(a, b):
    return max(float((a[k].double() - b[k].double()).abs().max()) for k in a
               if a[k].is_floating_point())


def test_shards_cover_the_single_process_order_once_per_epoch():
    order = epoch_order(11, 3, seed=5)
    for world in (1, 2, 3, 4):
        plans = [plan_epoch(order, 4, DistContext(r, world, r)) for r in range(world)]
        assert len({len(p) for p in plans}) == 1  # every rank takes the same number of steps
        seen = sorted(pos for p in plans for s in p if s["weight"] > 0 for pos in s["positions"])
        assert seen == list(range(len(order)))
        for step in range(len(plans[0])):  # the weights of a global batch sum to the world
            assert sum(p[step]["weight"] for p in plans) == pytest.approx(world)


@pytest.mark.slow
def test_two_processes_reach_the_weights_of_one_and_resume(tiny_data, tmp_path, capsys):
    single, dist_run = tmp_path / "single", tmp_path / "ddp"
    # the one-process reference samples per image as torchrun's ranks always do
    assert main(_args(tiny_data, single, 2) + ["--per-image-sampling"]) == 0, \
        capsys.readouterr().err
    first = _torchrun(_args(tiny_data, dist_run, 1))
    assert first.returncode == 0, first.stderr[-3000:]
    after_one = load_checkpoint(dist_run / "last.pt")
    assert after_one["epoch"] == 1
    resumed = _torchrun(_args(tiny_data, dist_run, 2) + ["--resume"])
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    a = load_checkpoint(single / "last.pt")
    b = load_checkpoint(dist_run / "last.pt")
    assert a["iteration"] == b["iteration"] == 6  # 3 global batches per epoch, 2 epochs
    sa, sb = a["state_dict"], b["state_dict"]
    assert sa.keys() == sb.keys()
    diff = _max_diff(sa, sb)
    moved = _max_diff(sa, after_one["state_dict"])  # what the second epoch changed
    print(f"max |single - 2 processes| over all weights after 6 steps: {diff:.3g} "
          f"(the second epoch moved them by up to {moved:.3g})")
    for k in sa:
        torch.testing.assert_close(sb[k], sa[k], atol=ATOL, rtol=RTOL, msg=k)
    assert moved > 100 * diff
    ra, rb = _rows(single), _rows(dist_run)
    assert [r["epoch"] for r in rb] == ["1", "2"]
    for x, y in zip(ra, rb):
        for k in ("loss", "loss_classifier", "loss_objectness"):
            assert float(y[k]) == pytest.approx(float(x[k]), rel=1e-4, abs=1e-6), k
        assert y["val_map_50"] != "" and float(y["val_map_50"]) == pytest.approx(
            float(x["val_map_50"]), abs=1e-6)
    # rank 0 alone writes: one TensorBoard file per launch, no stray temporary files
    assert len(list((dist_run / "tb").glob("events.out.tfevents.*"))) == 2
    assert not list(dist_run.glob(".*.tmp"))


def test_a_global_batch_loss_is_the_weighted_mean_of_its_shares(tiny_data):
    """The property DDP equivalence rests on: with per-image seeded sampling, a global
    batch's losses equal the share-weighted mean of its shares' losses."""
    from detector.data.dataset import collate
    from detector.data.spec import build_dataset
    from detector.model import build_model
    from detector.model.sampling import with_sampling_seed

    ds, _, _ = build_dataset([str(tiny_data)], "mosaic")
    torch.manual_seed(0)
    model = build_model("raw-cam", backbone="resnet18", box_batch_size_per_image=8,
                        box_head_width=64, rpn_batch_size_per_image=32).train()

    def losses(positions):
        images, targets, cameras = collate([ds[p] for p in positions])
        targets = [with_sampling_seed(t, 7, 0, p) for t, p in zip(targets, positions)]
        torch.manual_seed(len(positions))  # torch's global RNG must not matter any more
        with torch.no_grad():
            return {k: float(v) for k, v in model.compute_losses(images, cameras, targets).items()}

    whole, one, two = losses([0, 1, 2]), losses([0]), losses([1, 2])
    for k in whole:
        assert whole[k] == pytest.approx(one[k] / 3 + two[k] * 2 / 3, rel=1e-6, abs=1e-8), k


def _experiment_args(data, out):
    # the smoke recipe with the equivalence test's sizes (RoI and anchor samples every frame
    # fills, an uneven split of the global batch of 3); per-image sampling recorded in the
    # recipe, so that the one-process experiment samples as the ranks do
    sets = ["backbone=resnet18", "batch=3", "epochs=2", "per_image_sampling=true",
            "model_options.box_batch_size_per_image=8", "model_options.box_head_width=64",
            "model_options.rpn_batch_size_per_image=32"]
    return ["experiment", "table1", "--train", f"{data}#train", "--test", f"{data}#test",
            "--preset", "smoke", "--seeds", "1", "--kinds", "raw-cam", "--out", str(out),
            "--device", "cpu", "--threads", "1",
            *[a for kv in sets for a in ("--set", kv)]]


@pytest.mark.slow
def test_an_experiment_under_torchrun_trains_its_runs_like_one_process(tiny_data, tmp_path,
                                                                        capsys):
    """``torchrun ... -m detector experiment table1``: the ranks train each run together
    (the weights of one process), evaluate it with gathered detections (its metrics), rank
    0 alone writes the files and speaks, and a second launch keeps the finished run."""
    import json

    single, dist_run = tmp_path / "single", tmp_path / "ddp"
    assert main(_experiment_args(tiny_data, single) + ["--quiet"]) == 0, capsys.readouterr().err
    first = _torchrun(_experiment_args(tiny_data, dist_run))
    assert first.returncode == 0, first.stderr[-3000:]
    run_a, run_b = single / "runs" / "raw-cam-seed0", dist_run / "runs" / "raw-cam-seed0"
    a, b = load_checkpoint(run_a / "last.pt"), load_checkpoint(run_b / "last.pt")
    assert a["iteration"] == b["iteration"] == 4  # 2 global batches of 3 per epoch, 2 epochs
    for k in a["state_dict"]:
        torch.testing.assert_close(b["state_dict"][k], a["state_dict"][k], atol=ATOL,
                                   rtol=RTOL, msg=k)
    ma = json.loads((run_a / "eval" / "metrics.json").read_text())
    mb = json.loads((run_b / "eval" / "metrics.json").read_text())
    assert mb["overall"]["images"] == ma["overall"]["images"] == 2  # both test items gathered
    for k in ("map_50", "map"):
        assert mb["overall"][k] == pytest.approx(ma["overall"][k], abs=1e-6), k
    assert (dist_run / "table1.md").is_file() and (run_b / "run.json").is_file()
    assert first.stderr.count("[table1 1/1] raw-cam-seed0: trained") == 1  # rank 0 speaks
    assert first.stdout.count("detector experiment table1:") == 1
    assert not list(dist_run.rglob("*.tmp")) and not list(dist_run.rglob(".*.tmp"))
    again = _torchrun(_experiment_args(tiny_data, dist_run))
    assert again.returncode == 0, again.stderr[-3000:]
    assert "raw-cam-seed0: kept" in again.stderr
    assert load_checkpoint(run_b / "last.pt")["iteration"] == 4


@pytest.fixture(scope="module")
def masked_data(tmp_path_factory):
    from fixtures_canonical import make_masked_dataset

    return make_masked_dataset(tmp_path_factory.mktemp("masked") / "ds", n=8, size=(64, 64),
                               seed=5)


@pytest.mark.slow
def test_the_augmentation_recipe_under_torchrun_gives_the_weights_of_one_process(
        masked_data, tmp_path, capsys):
    """cpu-small's copy-paste (and the other levers of issue 21: re-exposure, scale jitter)
    under torchrun: every item's augmentation is drawn from its own seeded generator, so two
    ranks reach the weights of one process that samples per image."""
    augment = ["--augment", "paste,reexpose,jitter,flip", "--paste-probability", "1.0"]
    single, dist_run = tmp_path / "single", tmp_path / "ddp"
    plain = tmp_path / "plain"
    assert main(_args(masked_data, single, 1) + augment + ["--per-image-sampling"]) == 0, \
        capsys.readouterr().err
    assert main(_args(masked_data, plain, 1) + ["--per-image-sampling"]) == 0
    res = _torchrun(_args(masked_data, dist_run, 1) + augment)
    assert res.returncode == 0, res.stderr[-3000:]
    a, b = load_checkpoint(single / "last.pt"), load_checkpoint(dist_run / "last.pt")
    assert a["iteration"] == b["iteration"] == 3
    diff = _max_diff(a["state_dict"], b["state_dict"])
    # the augmentation changed what was learned: the plain run's weights are far away
    apart = _max_diff(a["state_dict"], load_checkpoint(plain / "last.pt")["state_dict"])
    print(f"max |single - 2 processes| with the levers on: {diff:.3g}; "
          f"|levers - no augmentation|: {apart:.3g}")
    for k in a["state_dict"]:
        torch.testing.assert_close(b["state_dict"][k], a["state_dict"][k], atol=ATOL,
                                   rtol=RTOL, msg=k)
    assert apart > 100 * max(diff, 1e-9)


@pytest.mark.slow
def test_rank_0s_refusal_stops_every_rank(tiny_data, tmp_path):
    """Rank 0 alone checks the --out folder; its sentence reaches the other rank, which
    stops too instead of waiting for rank 0 forever."""
    out = tmp_path / "busy"
    out.mkdir()
    (out / "notes.txt").write_text("someone else's folder")
    res = _torchrun(_experiment_args(tiny_data, out))
    assert res.returncode != 0, res.stderr[-3000:]
    assert res.stderr.count("the folder is not empty") == 2  # one sentence per rank
    # rank 0 stopped on the input error; the other rank either did the same or was ended by
    # torchrun's agent once rank 0 had failed (a race in the agent, seen under load), after
    # it had said its sentence
    assert res.stderr.count("exitcode  : 2") >= 1
    # the one traceback is torchrun's own report that its workers failed, none of ours
    assert res.stderr.count("Traceback") == 1 and "ChildFailedError" in res.stderr
    assert "/detector/" not in res.stderr and "InputError" not in res.stderr
    assert not (out / "experiment.yaml").exists()
