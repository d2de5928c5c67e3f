"""Training: learning for real on generator output, resume == uninterrupted, the CLI run
folder, non-finite losses, corrupt checkpoints."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import torch
import yaml

from detector.checkpoint import load_checkpoint, model_from_checkpoint, save_checkpoint
from detector.cli import main
from detector.engine.evaluate import evaluate_model
from detector.engine.train import Hooks, NonFiniteLossError, TrainConfig, train
from detector.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
#: Eight street scenes from the generator, made with
#: ``synth generate --n 8 --out datasets/fixtures/synth8 --width 128 --height 96 --spp 4 --seed 0``
SYNTH8 = ROOT / "datasets" / "fixtures" / "synth8"
SMALL = {"box_batch_size_per_image": 64, "box_head_width": 256, "rpn_batch_size_per_image": 64}
TINY = {"box_batch_size_per_image": 32, "box_head_width": 64, "rpn_batch_size_per_image": 32}


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    from fixtures_canonical import make_canonical_dataset

    return make_canonical_dataset(tmp_path_factory.mktemp("data") / "ds", n=8, size=(64, 64),
                                  seed=4)


class StopAt(Hooks):
    """Stop once the training-set mAP@0.5 reaches a target."""

    def __init__(self, target: float) -> None:
        self.target = target

    def on_epoch_end(self, epoch, record):
        return (record.get("val_map_50") or 0.0) >= self.target


def test_raw_cam_overfits_eight_generated_images(tmp_path):
    assert (SYNTH8 / "manifest.json").is_file(), "the generator fixture is missing"
    assert json.loads((SYNTH8 / "manifest.json").read_text())["source"] == "synth"
    cfg = TrainConfig(data=[str(SYNTH8)], val=[str(SYNTH8)], out=str(tmp_path / "run"),
                      model="raw-cam", backbone="resnet18", epochs=100, lr=0.01,
                      warmup_iters=10, lr_steps=[1000], grad_clip=5.0, augment="none",
                      val_every=5, model_options={**SMALL, "norm": "group", "fpn_channels": 128},
                      progress=False)
    result = train(cfg, hooks=StopAt(0.9))
    assert result.epochs_done < 100, f"no mAP@0.5 >= 0.9 in 100 epochs: {result.history[-1]}"
    # judge the saved weights independently: reload last.pt, evaluate on the training images
    model = model_from_checkpoint(result.last_checkpoint)
    from detector.data.dataset import RawDetectionDataset

    metrics = evaluate_model(model, RawDetectionDataset(SYNTH8))
    assert metrics["overall"]["objects"] >= 10
    assert metrics["overall"]["map_50"] >= 0.9, metrics["overall"]
    assert metrics["overall"]["map_50"] == pytest.approx(result.history[-1]["val_map_50"])


class KillAt(Hooks):
    def __init__(self, epoch: int, step: int) -> None:
        self.at = (epoch, step)

    def on_step(self, epoch, step, losses):
        if (epoch, step) == self.at:
            raise KeyboardInterrupt("simulated kill")


def _tiny_cfg(data, out, **kw):
    base = dict(data=[f"{data}"], out=str(out), model="raw-cam", backbone="resnet18",
                epochs=2, lr=0.005, warmup_iters=2, model_options=TINY, progress=False, seed=7)
    base.update(kw)
    return TrainConfig(**base)


def test_resume_reaches_the_same_weights_as_an_uninterrupted_run(tiny_data, tmp_path):
    a = train(_tiny_cfg(tiny_data, tmp_path / "a"))
    with pytest.raises(KeyboardInterrupt):
        train(_tiny_cfg(tiny_data, tmp_path / "b"), hooks=KillAt(epoch=1, step=0))
    assert load_checkpoint(tmp_path / "b" / "last.pt")["epoch"] == 1  # killed mid-epoch 2
    b = train(_tiny_cfg(tiny_data, tmp_path / "b"), resume=True)
    assert a.iterations == b.iterations == 4
    ca, cb = load_checkpoint(a.last_checkpoint), load_checkpoint(b.last_checkpoint)
    assert ca["state_dict"].keys() == cb["state_dict"].keys()
    for k in ca["state_dict"]:
        assert torch.equal(ca["state_dict"][k], cb["state_dict"][k]), k
    assert torch.equal(ca["rng"]["torch"], cb["rng"]["torch"])

    def rows(run):
        with open(run / "metrics.csv") as f:
            return [{k: v for k, v in r.items() if k != "seconds"} for r in csv.DictReader(f)]

    assert rows(tmp_path / "a") == rows(tmp_path / "b") and len(rows(tmp_path / "a")) == 2
    with pytest.raises(InputError, match="lr was 0.005"):
        train(_tiny_cfg(tiny_data, tmp_path / "b", lr=0.1, epochs=3), resume=True,
              given={"lr", "epochs"})


def test_validation_during_training_does_not_change_the_weights(tiny_data, tmp_path):
    plain = train(_tiny_cfg(tiny_data, tmp_path / "plain", epochs=2))
    checked = train(_tiny_cfg(tiny_data, tmp_path / "val", epochs=2, val=[str(tiny_data)]))
    assert checked.history[0]["val_map_50"] is not None
    a = load_checkpoint(plain.last_checkpoint)["state_dict"]
    b = load_checkpoint(checked.last_checkpoint)["state_dict"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_train_command_writes_a_complete_run_folder(tiny_data, tmp_path, capsys):
    out = tmp_path / "run"
    args = ["train", "--data", f"{tiny_data}#train", "--val", f"{tiny_data}#test",
            "--model", "raw", "--backbone", "resnet18", "--epochs", "1", "--out", str(out),
            "--box-batch-size", "32", "--box-head-width", "64", "--quiet"]
    assert main(args) == 0, capsys.readouterr().err
    for name in ("config.yaml", "camera_stats.json", "data_mix.json", "metrics.csv", "last.pt",
                 "best.pt", "anchors.json"):
        assert (out / name).is_file(), name
    assert list((out / "tb").glob("events.out.tfevents.*"))
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["train"]["model"] == "raw" and config["train"]["batch"] == 4
    assert config["model"]["kind"] == "raw" and config["model"]["box_head_width"] == 64
    assert config["train"]["lr_steps"] and config["train"]["warmup_iters"] == 2
    ckpt = load_checkpoint(out / "last.pt")
    stats = json.loads((out / "camera_stats.json").read_text())
    assert ckpt["camera_stats"] == stats and len(stats["mean"]) == 4
    assert ckpt["train_config"]["data"] == [f"{tiny_data}#train"]
    assert ckpt["model_config"]["image_std"][0] > 0  # fitted on the training mosaics
    with open(out / "metrics.csv") as f:
        row = next(csv.DictReader(f))
    assert float(row["loss"]) > 0 and row["val_map_50"] != ""
    capsys.readouterr()
    assert main(args) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert main(["train", "--out", str(out), "--resume", "--lr", "1", "--quiet"]) == 2
    assert "lr was 0.002" in capsys.readouterr().err
    assert main(["train", "--out", str(out), "--resume", "--epochs", "2", "--quiet"]) == 0
    with open(out / "metrics.csv") as f:
        assert [r["epoch"] for r in csv.DictReader(f)] == ["1", "2"]


def test_camera_branch_learns_from_the_start_without_decay_on_its_gate(tiny_data, tmp_path):
    """raw-cam starts equal to raw (gate = 1), then its gate moves: the branch has its own lr
    (camera_lr_factor x lr) and no weight decay on the gate; its gradient norm and gate
    spread are logged per epoch."""
    from detector.engine.train import param_groups

    cfg = _tiny_cfg(tiny_data, tmp_path / "cam", epochs=3, lr=0.01, camera_lr_factor=10.0)
    result = train(cfg)
    model = model_from_checkpoint(result.last_checkpoint)
    groups = {g["name"]: g for g in param_groups(model, cfg.resolved(4))}
    assert groups["camera"]["lr"] == pytest.approx(0.1)
    assert groups["camera_gate"]["weight_decay"] == 0.0 and groups["image"]["weight_decay"] > 0
    enc = model.frcnn.backbone.encoder
    assert [p is enc.alpha for p in groups["camera_gate"]["params"]] == [True]
    first, last = result.history[0], result.history[-1]
    assert first["camera_grad_norm"] > 0
    assert last["gate_max"] - last["gate_min"] > first["gate_max"] - first["gate_min"] > 0
    assert last["gate_max"] - last["gate_min"] > 1e-3  # far from the identity
    with open(tmp_path / "cam" / "metrics.csv") as f:
        row = list(csv.DictReader(f))[-1]
    assert float(row["gate_max"]) > 1.0 > float(row["gate_min"])
    raw = train(_tiny_cfg(tiny_data, tmp_path / "raw", model="raw", epochs=1))
    assert "camera_grad_norm" not in raw.history[0]


def test_train_command_starts_from_a_preset_and_overrides_it(tiny_data, tmp_path, capsys):
    out = tmp_path / "preset"
    args = ["train", "--data", f"{tiny_data}#train", "--model", "raw", "--preset", "smoke",
            "--lr", "0.001", "--out", str(out), "--threads", "1", "--quiet"]
    assert main(args) == 0, capsys.readouterr().err
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["train"]["backbone"] == "mobilenet_v3" and config["train"]["epochs"] == 1
    assert config["train"]["lr"] == 0.001  # the command line wins over the recipe
    assert config["model"]["box_head_width"] == 32
    assert main(["train", "--data", f"{tiny_data}#train", "--preset", "gpu", "--out",
                 str(tmp_path / "x"), "--quiet"]) == 2
    assert "unknown preset 'gpu'" in capsys.readouterr().err


class NaNAfterFirstEpoch(torch.utils.data.Dataset):
    """Bad data reaching the model: every image turns to NaN from the second epoch on."""

    def __init__(self, ds):
        self.ds, self.epoch = ds, 0
        self.representation = ds.representation

    def __len__(self):
        return len(self.ds)

    def set_epoch(self, epoch):
        self.epoch = epoch
        self.ds.set_epoch(epoch)

    def camera_vectors(self):
        return self.ds.camera_vectors()

    def __getitem__(self, i):
        image, target, camera = self.ds[i]
        return (image * float("nan") if self.epoch >= 1 else image), target, camera


def test_non_finite_loss_stops_and_keeps_the_last_good_checkpoint(tiny_data, tmp_path):
    from detector.data.spec import build_dataset

    ds, _, mix = build_dataset([str(tiny_data)], "mosaic")
    cfg = _tiny_cfg(tiny_data, tmp_path / "run", epochs=3)
    pattern = (r"non-finite loss .* at epoch 2, step 1 .*"
               r"last good checkpoint .*last.pt \(after epoch 1\)")
    with pytest.raises(NonFiniteLossError, match=pattern):
        train(cfg, datasets=(NaNAfterFirstEpoch(ds), None, mix, None))
    ckpt = load_checkpoint(tmp_path / "run" / "last.pt")
    assert ckpt["epoch"] == 1
    assert all(torch.isfinite(v).all() for v in ckpt["state_dict"].values()
               if v.is_floating_point())


def test_corrupt_checkpoints_are_clear_errors(tmp_path, capsys):
    from detector.model import build_model

    torch.manual_seed(0)
    model = build_model("raw", backbone="resnet18", **TINY)
    good = save_checkpoint(tmp_path / "good.pt", model)
    data = good.read_bytes()
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(data[: len(data) // 2])
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint" * 100)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    for path, message in ((truncated, "not a readable checkpoint"),
                          (garbage, "not a readable checkpoint"),
                          (foreign, "not a rawsight checkpoint"),
                          (tmp_path / "missing.pt", "no such checkpoint")):
        with pytest.raises(InputError, match=message):
            load_checkpoint(path)
    assert main(["evaluate", "--checkpoint", str(truncated), "--data", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "truncated.pt: not a readable checkpoint" in err and "Traceback" not in err
    ckpt = load_checkpoint(good)
    ckpt["state_dict"].pop(next(iter(ckpt["state_dict"])))
    with pytest.raises(InputError, match="weights do not fit a raw resnet18 model"):
        model_from_checkpoint(ckpt)
    rebuilt = model_from_checkpoint(good)
    x = [torch.rand(1, 64, 64)]
    model.eval()
    a, b = model.detect(x), rebuilt.detect(x)
    assert torch.equal(a[0]["scores"], b[0]["scores"])
