"""--amp: autocast to bfloat16 on the CPU (the convolutions really run in bfloat16), float32
losses and gradients, a full training run, and the setting kept on --resume."""

from __future__ import annotations

import math

import pytest
import torch

from detector.data.camera import CameraStats
from detector.engine.train import TrainConfig, train
from detector.engine.train_step import Stepper, autocast_dtype
from detector.errors import InputError
from detector.model import build_model

CAMERAS = torch.tensor([[100.0, 1 / 1000, 2.8, 18.0], [3200.0, 1 / 15, 11.0, 55.0]])
TINY = {"box_batch_size_per_image": 32, "box_head_width": 64, "rpn_batch_size_per_image": 32}


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    from fixtures_canonical import make_canonical_dataset

    return make_canonical_dataset(tmp_path_factory.mktemp("data") / "ds", n=8, size=(64, 64),
                                  seed=4)


def test_amp_runs_the_backbone_in_bfloat16_on_the_cpu_with_float32_losses_and_grads():
    torch.manual_seed(0)
    model = build_model("raw-cam", backbone="resnet18", camera_stats=CameraStats.fit(
        CAMERAS.double().numpy()), **TINY).train()
    seen = []
    model.frcnn.backbone.register_forward_hook(
        lambda mod, args, out: seen.append({k: v.dtype for k, v in out.items()}))
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.SGD(params, lr=0.01)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda it: 1.0)
    device = torch.device("cpu")
    assert autocast_dtype(device) == torch.bfloat16
    images = [torch.rand(1, 64, 96), torch.rand(1, 80, 64)]
    targets = [{"boxes": torch.tensor([[8.0, 10.0, 40.0, 30.0]]), "labels": torch.tensor([1])}] * 2
    before = [p.detach().clone() for p in params]
    for amp, dtype in ((False, torch.float32), (True, torch.bfloat16)):
        stepper = Stepper(model, opt, sched, params, device=device, amp=amp, grad_clip=1.0)
        assert not stepper.scaler.is_enabled()  # no loss scaling with bfloat16
        losses = stepper.forward(images, CAMERAS, targets)
        assert set(seen[-1].values()) == {dtype}  # every FPN level, gated, in that dtype
        assert all(v.dtype == torch.float32 and math.isfinite(float(v.detach()))
                   for v in losses.values())
        stepper.backward(sum(losses.values()))
        assert all(p.grad.dtype == torch.float32 for p in params if p.grad is not None)
        stepper.step()
    assert all(p.dtype == torch.float32 for p in params)
    assert any(not torch.equal(a, p) for a, p in zip(before, params))


def test_train_with_amp_and_resume_keeps_it(tiny_data, tmp_path):
    cfg = dict(data=[str(tiny_data)], out=str(tmp_path / "run"), model="raw-cam",
               backbone="resnet18", epochs=1, lr=0.005, warmup_iters=2, model_options=TINY,
               progress=False, seed=7, amp=True)
    result = train(TrainConfig(**cfg))
    assert result.iterations == 2 and math.isfinite(result.history[0]["loss"])
    cfg.update(epochs=2, amp=False)
    with pytest.raises(InputError, match="amp was True"):
        train(TrainConfig(**cfg), resume=True, given={"epochs", "amp"})
    cfg["amp"] = True
    assert train(TrainConfig(**cfg), resume=True, given={"epochs"}).epochs_done == 2
