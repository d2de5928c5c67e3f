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


def test_experiment_under_torchrun_is_a_clear_error(monkeypatch):
    from detector.errors import InputError
    from detector.experiment.runner import Runtime, execute

    monkeypatch.setenv("WORLD_SIZE", "2")
    monkeypatch.setenv("RANK", "0")
    with pytest.raises(InputError, match="does not run under torchrun"):
        execute([], Runtime(), title="table1")
