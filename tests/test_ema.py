"""Weight averaging (issue 21, lever 4): the update rule, swap-in, and a run that evaluates
and saves the average beside the raw weights and resumes it to the same bytes."""

from __future__ import annotations

import csv
import math

import pytest
import torch
from test_train import KillAt

from detector.checkpoint import load_checkpoint, model_from_checkpoint
from detector.engine.ema import ModelEma
from detector.engine.train import TrainConfig, train
from detector.errors import InputError

TINY = {"box_batch_size_per_image": 16, "box_head_width": 32, "rpn_batch_size_per_image": 32,
        "rpn_pre_nms_top_n_train": 100, "rpn_post_nms_top_n_train": 50,
        "rpn_pre_nms_top_n_test": 50, "rpn_post_nms_top_n_test": 25}


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    from fixtures_canonical import make_canonical_dataset

    return make_canonical_dataset(tmp_path_factory.mktemp("data") / "ds", n=6, size=(48, 64),
                                  seed=3)


def test_the_average_follows_the_rule_with_its_warm_up():
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.BatchNorm1d(2))
    ema = ModelEma(model, decay=0.9, warmup_steps=4)
    expect = {k: v.clone() for k, v in model.state_dict().items()}
    for n in range(1, 6):
        with torch.no_grad():
            for p in model.parameters():
                p.add_(torch.randn_like(p))
        model.train()(torch.randn(5, 3))  # moves the BatchNorm running statistics
        ema.update(model)
        d = 0.9 * (1 - math.exp(-n / 4))
        for k, v in model.state_dict().items():
            expect[k] = d * expect[k] + (1 - d) * v if v.is_floating_point() else v.clone()
    for k, v in ema.shadow.items():
        assert torch.allclose(v, expect[k], atol=1e-6) if v.is_floating_point() \
            else torch.equal(v, expect[k]), k
    assert int(ema.shadow["1.num_batches_tracked"]) == 5  # integer buffers are copied


def test_swap_in_gives_the_average_and_restores_the_weights_exactly():
    model = torch.nn.Linear(4, 4)
    ema = ModelEma(model, decay=0.5)
    with torch.no_grad():
        model.weight.add_(1.0)
    before = {k: v.clone() for k, v in model.state_dict().items()}
    ema.update(model)
    with ema.swapped_in(model) as m:
        assert torch.allclose(m.weight, before["weight"] - 0.5)
    assert all(torch.equal(before[k], v) for k, v in model.state_dict().items())
    with pytest.raises(InputError, match="ema-decay"):
        ModelEma(model, decay=1.0)


def _cfg(data, out, **kw):
    base = dict(data=[f"{data}#train"], val=[f"{data}#test"], out=str(out), model="raw",
                backbone="mobilenet_v3", epochs=2, batch=2, lr=0.005, warmup_iters=1,
                model_options=TINY, progress=False, seed=5, ema_decay=0.9,
                ema_warmup_steps=2)
    base.update(kw)
    return TrainConfig(**base)


def test_a_run_evaluates_saves_and_resumes_its_average(tiny_data, tmp_path):
    a = train(_cfg(tiny_data, tmp_path / "a"))
    with open(tmp_path / "a" / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and all(r["val_ema_map_50"] != "" for r in rows)
    for name in ("ema.pt", "best-ema.pt", "best.pt", "last.pt"):
        assert (tmp_path / "a" / name).is_file(), name
    last, ema = load_checkpoint(a.last_checkpoint), load_checkpoint(tmp_path / "a" / "ema.pt")
    assert last["ema"]["updates"] == a.iterations
    # ema.pt holds the average, not the raw weights, and is a model checkpoint like best.pt
    assert any(not torch.equal(last["state_dict"][k], ema["state_dict"][k])
               for k in ema["state_dict"] if ema["state_dict"][k].is_floating_point())
    assert all(torch.equal(last["ema"]["shadow"][k], v) for k, v in ema["state_dict"].items())
    model_from_checkpoint(tmp_path / "a" / "ema.pt")

    with pytest.raises(KeyboardInterrupt):
        train(_cfg(tiny_data, tmp_path / "b"), hooks=KillAt(epoch=1, step=0))
    b = train(_cfg(tiny_data, tmp_path / "b"), resume=True)
    lb, eb = load_checkpoint(b.last_checkpoint), load_checkpoint(tmp_path / "b" / "ema.pt")
    assert lb["ema"]["updates"] == last["ema"]["updates"]
    for k in ema["state_dict"]:
        assert torch.equal(ema["state_dict"][k], eb["state_dict"][k]), k
        assert torch.equal(last["state_dict"][k], lb["state_dict"][k]), k


def test_the_average_does_not_change_the_raw_weights(tiny_data, tmp_path):
    plain = train(_cfg(tiny_data, tmp_path / "plain", epochs=1, ema_decay=None))
    averaged = train(_cfg(tiny_data, tmp_path / "ema", epochs=1))
    a = load_checkpoint(plain.last_checkpoint)["state_dict"]
    b = load_checkpoint(averaged.last_checkpoint)["state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    with open(tmp_path / "plain" / "metrics.csv") as f:
        assert "val_ema_map_50" not in f.readline()
