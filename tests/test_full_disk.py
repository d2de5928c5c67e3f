"""A full disk loses nothing and leaves nothing broken: dataset items appear whole or not at
all, ``synth generate`` stops at the first "no space" with one sentence, a second run on the
same folder is refused, and a checkpoint that does not fit keeps the previous one.

The small filesystems are tmpfs mounts (``mount -t tmpfs -o size=...``), which needs root;
without it these tests are skipped with the reason."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from rawsight_format.atomic import is_temporary
from rawsight_format.diskspace import DiskFullError
from rawsight_format.folder import DatasetFolder
from rawsight_format.voc import VocAnnotation, VocObject


def _mount(path: Path, size: str) -> None:
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                   check=True, capture_output=True, text=True)


@pytest.fixture
def small_disk(tmp_path):
    """``make(size)`` -> a fresh folder on a tmpfs of that size (``remount(size)`` grows it)."""
    mounted = []

    def make(size: str) -> Path:
        path = tmp_path / f"disk{len(mounted)}"
        path.mkdir()
        try:
            _mount(path, size)
        except (OSError, subprocess.CalledProcessError) as exc:
            reason = getattr(exc, "stderr", "") or str(exc)
            pytest.skip(f"cannot mount a small tmpfs here (needs root): {reason.strip()}")
        mounted.append(path)
        return path

    def remount(path: Path, size: str) -> None:
        subprocess.run(["mount", "-o", f"remount,size={size}", str(path)], check=True)

    make.remount = remount
    yield make
    for path in mounted:
        subprocess.run(["umount", "-l", str(path)], check=False)


def _files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file())


def _item(k: int, size: int):
    rng = np.random.default_rng(k)
    ann = VocAnnotation(f"{k:06d}.png", 64, 48, 3, [VocObject("car", (2.0, 2.0, 20.0, 10.0))])
    meta = {"width": 64, "height": 48, "cfa_pattern": "RGGB", "black_level": 0.0,
            "white_level": 4095.0, "source": "test",
            "camera": {"iso": 100.0, "exposure_time_s": 0.01, "f_number": 4.0,
                       "focal_length_mm": 35.0}}
    return dict(meta=meta, annotation=ann, raw=rng.bytes(size), rgb_png=rng.bytes(size // 2))


def _fill_leaving(folder: Path, free_bytes: int) -> Path:
    """Fill the filesystem of ``folder`` until about ``free_bytes`` are free."""
    import os

    st = os.statvfs(folder)
    filler = folder / "filler"
    filler.write_bytes(b"\0" * max(st.f_bavail * st.f_frsize - free_bytes, 0))
    return filler


def test_commit_item_on_a_full_disk_leaves_no_part_of_the_item(small_disk):
    root = small_disk("512k")
    folder = DatasetFolder(root / "ds", raw_suffix=".npy")
    items = {f"{k:06d}": _item(k, 40_000) for k in range(3)}
    for k in range(3):  # raw 4 KB, then a 40 KB rendition
        items[f"{k:06d}"]["raw"] = items[f"{k:06d}"]["raw"][:4000]
    for item_id in ("000000", "000001"):
        folder.commit_item(item_id, **items[item_id])
    filler = _fill_leaving(root, 12_000)  # room for the raw file, not for the rendition
    with pytest.raises(OSError) as info:
        folder.commit_item("000002", **items["000002"])
    assert info.value.errno == 28
    files = _files(root / "ds")
    assert not [p for p in files if "000002" in p.name], "the failed item left files"
    assert not [p for p in files if is_temporary(p)], "temporaries were left behind"
    for item_id in ("000000", "000001"):  # the items before are whole
        assert folder.is_complete(item_id)
        assert (root / "ds" / "raw" / f"{item_id}.npy").read_bytes() == items[item_id]["raw"]
    filler.unlink()
    folder.commit_item("000002", **items["000002"])
    assert folder.is_complete("000002")


@dataclass
class FlatOutput:
    radiance: np.ndarray
    instances: np.ndarray
    labels: list
    stats: dict


class FlatBackend:
    """A fast stand-in renderer (as in test_backend.py): a grey world, same seed same bytes."""

    def render(self, scene, *, width, height, spp, seed):
        from synth import units

        luminance = 0.18 * max(scene.lighting.illuminance_lux, 1.0) / np.pi
        grain = 1.0 + 0.01 * np.random.default_rng(seed).standard_normal((height, width, 1))
        radiance = (units.radiance_from_luminance(luminance) * grain).astype(np.float32)
        return FlatOutput(radiance, np.zeros((height, width), np.uint16), [],
                          {"variant": "flat", "spp": spp})


def test_generate_stops_at_a_full_disk_and_a_rerun_finishes_the_same_bytes(small_disk, tmp_path,
                                                                            capsys):
    from synth.dataset.folder_guard import guarded_generate
    from synth.dataset.item import build_job

    job = build_job(width=96, height=64, spp=2, seed=4)
    reference = tmp_path / "reference"
    assert guarded_generate(job, reference, 6, renderer=FlatBackend(), progress=False)["manifest"]
    disk = small_disk("96k")  # a few items' worth (tmpfs counts whole 4 KB pages)
    out = disk / "ds"
    with pytest.raises(DiskFullError) as info:
        guarded_generate(job, out, 6, renderer=FlatBackend(), progress=True)
    message = str(info.value)
    assert "the disk is full" in message and "still needs about" in message
    assert "remaining items" in message and "rerun the same command" in message
    assert "failed:" not in capsys.readouterr().err  # stopped at the first, not one per item
    files = _files(out)
    assert not [p for p in files if is_temporary(p)]
    folder = DatasetFolder(out)
    ids = {p.stem for p in files if p.parent.name in ("raw", "rgb", "masks", "annotations",
                                                       "meta")}
    assert ids and all(folder.is_complete(i) for i in ids), "an item is half written"
    written = len(ids)
    assert 0 < written < 6
    assert f"from the {written} written" in message and f"for its {6 - written} remaining" in message
    # free space, rerun: the same dataset as an uninterrupted run
    small_disk.remount(disk, "8m")
    report = guarded_generate(job, out, 6, renderer=FlatBackend(), progress=False)
    assert report["failed"] == {} and len(report["kept"]) == written
    assert {p.relative_to(out): p.read_bytes() for p in _files(out)} == \
        {p.relative_to(reference): p.read_bytes() for p in _files(reference)}


def test_a_second_generate_on_the_same_folder_is_refused(tmp_path, capsys):
    from synth.cli import main
    from synth.dataset.folder_guard import lock_path

    out = tmp_path / "ds"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from filelock import FileLock; "
         f"lock = FileLock({str(lock_path(out))!r}); lock.acquire(); print('held', flush=True); "
         "sys.stdin.read()"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        rc = main(["generate", "--n", "2", "--out", str(out), "--width", "32", "--height", "24",
                   "--spp", "2", "--quiet", "--config",
                   str(Path(__file__).resolve().parents[1] / "scenes" / "street.yaml")])
        err = capsys.readouterr().err
        assert rc == 2 and "another run holds this folder" in err and "Traceback" not in err
        assert not (out / "raw").exists()  # nothing rendered
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)


def test_a_checkpoint_that_does_not_fit_keeps_the_previous_one(small_disk):
    import torch
    from torch import nn

    from detector.checkpoint import load_checkpoint, save_checkpoint

    class Tiny(nn.Module):
        config = {"kind": "raw"}
        camera_stats = None

        def __init__(self):
            super().__init__()
            self.layer = nn.Linear(100, 100)  # 40 KB of weights

    disk = small_disk("64k")  # one checkpoint fits, a second beside it (the temporary) not
    model = Tiny()
    path = save_checkpoint(disk / "last.pt", model, epoch=1)
    with torch.no_grad():
        model.layer.weight.add_(1.0)
    with pytest.raises(DiskFullError, match="last.pt: the disk is full.*previous last.pt is kept"):
        save_checkpoint(path, model, epoch=2)
    kept = load_checkpoint(path)  # readable, and the first one
    assert kept["epoch"] == 1
    assert not torch.equal(kept["state_dict"]["layer.weight"], model.layer.weight)
    assert [p.name for p in disk.iterdir()] == ["last.pt"]  # no temporary left
    # with room, the next save replaces it
    (disk / "last.pt").unlink()
    assert load_checkpoint(save_checkpoint(path, model, epoch=2))["epoch"] == 2


def test_train_on_a_full_disk_keeps_last_pt_and_resumes(small_disk, tmp_path):
    """``detector train``: epoch 2's checkpoints do not fit; the run stops with one sentence,
    epoch 1's ``last.pt`` stays readable, and ``--resume`` finishes once there is room."""
    import os

    from fixtures_canonical import make_canonical_dataset

    from detector.checkpoint import load_checkpoint
    from detector.engine.train import TrainConfig, train

    data = make_canonical_dataset(tmp_path / "data", n=4, size=(48, 48), seed=4)
    tiny = dict(box_batch_size_per_image=16, box_head_width=32, rpn_batch_size_per_image=32,
                rpn_pre_nms_top_n_train=64, rpn_post_nms_top_n_train=32,
                rpn_pre_nms_top_n_test=50, rpn_post_nms_top_n_test=20)

    def cfg(epochs):
        return TrainConfig(data=[str(data)], out=str(disk / "run"), model="raw",
                           backbone="resnet18", epochs=epochs, lr=0.005, warmup_iters=2,
                           model_options=tiny, progress=False, seed=7)

    disk = small_disk("1g")
    train(cfg(1))
    st = os.statvfs(disk)
    used = (st.f_blocks - st.f_bfree) * st.f_frsize
    small_disk.remount(disk, str(used + 1024 * 1024))  # 1 MB to spare: no second checkpoint
    with pytest.raises(DiskFullError, match="the disk is full"):
        train(cfg(2), resume=True, given={"epochs"})
    kept = load_checkpoint(disk / "run" / "last.pt")
    assert kept["epoch"] == 1 and "optimizer" in kept
    assert not [p for p in (disk / "run").iterdir() if p.name.startswith(".")]  # no temporary
    small_disk.remount(disk, "1g")
    result = train(cfg(2), resume=True, given={"epochs"})
    assert load_checkpoint(result.last_checkpoint)["epoch"] == 2
