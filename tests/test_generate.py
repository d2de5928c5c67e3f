"""``synth generate`` / ``synth sweep``: same seed same bytes, resume, workers, Ray, sweeps.

The byte-identity tests use the real Mitsuba renderer at tiny sizes (32 x 24, 2 spp);
orchestration details (render counts of sweep kinds, failure reporting) also run with a
small stand-in renderer that follows the ``synth.render.renderer.Renderer`` contract.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from synth import units
from synth.cli import main
from synth.dataset.generate import generate_dataset
from synth.dataset.item import build_job, item_seed
from synth.dataset.sweep import SweepSpec, sweep
from synth.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
#: Procedural scenes, named (without --config an installed library picks street-library.yaml).
PROCEDURAL = ["--config", str(ROOT / "scenes" / "street.yaml")]
TINY = ["--width", "32", "--height", "24", "--spp", "2", "--seed", "5", "--quiet", *PROCEDURAL]
N = 2


def tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def assert_same_tree(a: Path, b: Path) -> None:
    ta, tb = tree(a), tree(b)
    assert sorted(ta) == sorted(tb)
    different = [k for k in ta if ta[k] != tb[k]]
    assert not different, different


class StandInRenderer:
    """Follows the Renderer contract: uniform radiance from the scene's illuminance with a
    seeded texture, one car label; counts ``render_calls``."""

    def __init__(self, fail_on: set[int] | None = None):
        self.render_calls = 0
        self.fail_on = fail_on or set()

    def render(self, scene, *, width, height, spp, seed):
        self.render_calls += 1
        if scene.seed in self.fail_on:
            self.fail_on.discard(scene.seed)
            raise RuntimeError("simulated renderer crash")
        lum = 0.18 * max(scene.lighting.illuminance_lux, 1.0) / np.pi
        rng = np.random.default_rng(seed)
        tex = 0.5 + rng.random((height, width, 1))
        radiance = (units.radiance_from_luminance(lum) * tex).astype(np.float32)
        inst = np.zeros((height, width), np.uint16)
        inst[2:8, 3:12] = 1
        label = {"id": 1, "class": "car", "box": [3, 2, 12, 8], "visible_pixels": 54,
                 "truncated": False, "occlusion": 0.0, "difficult": False}
        return SimpleNamespace(radiance=radiance, instances=inst, labels=[label],
                               stats={"variant": "stand-in", "seconds_total": time.time()})


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The reference: an uninterrupted single-process run with the real renderer."""
    out = tmp_path_factory.mktemp("gen") / "clean"
    assert main(["generate", "--n", str(N), "--out", str(out), *TINY]) == 0
    return out


def test_clean_run_is_a_complete_dataset(clean):
    import rawpy
    from pycocotools.coco import COCO

    from rawsight_format.manifest import read_manifest
    from rawsight_format.rawmeta import read_raw_metadata

    m = read_manifest(clean)
    assert m["ids"] == ["000000", "000001"] and m["seed"] == 5
    assert not (clean / ".rawsight-generate.json").exists()
    assert not list(clean.rglob("*.tmp"))
    COCO(str(clean / "coco.json"))
    for iid in m["ids"]:
        meta = json.loads((clean / "meta" / f"{iid}.json").read_text())
        assert meta["seed"] == item_seed(5, int(iid))
        assert meta["sensor"]["name"] == "nikon-d3200"
        raw_meta = read_raw_metadata(clean / meta["raw_file"])
        assert raw_meta.camera() == pytest.approx(meta["camera"])
        with rawpy.imread(str(clean / meta["raw_file"])) as raw:
            assert raw.raw_image_visible.shape == (24, 32)


def test_a_killed_run_resumes_to_the_same_bytes(clean, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "synth.cli", "generate", "--n", str(N), "--out", str(out), *TINY]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first = out / "meta" / "000000.json"
    deadline = time.time() + 120
    while not first.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait() == -signal.SIGKILL, "the run finished before it could be killed"
    assert first.exists() and not (out / "manifest.json").exists()
    kept = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.rglob("000000.*")}
    (out / "raw" / ".000001.dng.leftover.tmp").write_bytes(b"half a file")  # as if mid-write
    assert main(["generate", "--n", str(N), "--out", str(out), *TINY]) == 0
    assert {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in kept} == kept  # not rewritten
    assert_same_tree(clean, out)


def test_two_workers_give_the_same_bytes_as_one(clean, tmp_path):
    out = tmp_path / "w2"
    assert main(["generate", "--n", str(N), "--out", str(out), "--workers", "2", *TINY]) == 0
    assert_same_tree(clean, out)


def test_ray_gives_the_same_bytes(clean, tmp_path):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    assert main(["generate", "--n", str(N), "--out", str(out), "--ray", "auto",
                 "--workers", "2", *TINY]) == 0
    assert_same_tree(clean, out)


def test_iso_sweep_renders_each_scene_once(tmp_path):
    from synth.render.renderer import Renderer

    job = build_job(width=32, height=24, spp=2, seed=5)
    renderer = Renderer.from_config(job.scene_config)
    rep = sweep(job, SweepSpec("iso", (100.0, 400.0, 1600.0)), tmp_path / "s", 1,
                renderer=renderer, progress=False)
    assert rep["complete"] and renderer.render_calls == 1 and rep["renders"] == 1
    sig = {}
    for iso in (100, 400, 1600):
        d = tmp_path / "s" / f"iso={iso}"
        meta = json.loads((d / "meta" / "000000.json").read_text())
        assert meta["camera"]["iso"] == iso
        sig[iso] = meta
    # same scene, same exposure time and F-number in every value's dataset
    assert len({json.dumps(m["scene"], sort_keys=True) for m in sig.values()}) == 1
    assert len({m["camera"]["exposure_time_s"] for m in sig.values()}) == 1


def test_sweep_kinds_and_pair_mode(tmp_path):
    import rawpy

    job = build_job(width=32, height=24, spp=2, seed=1)
    r = StandInRenderer()
    rep = sweep(job, SweepSpec("exposure_time_s", (1 / 4000, 1 / 2000)), tmp_path / "t", 2,
                renderer=r, progress=False)
    assert rep["complete"] and r.render_calls == 2  # one per scene
    r = StandInRenderer()
    rep = sweep(job, SweepSpec("f_number", (4.0, 8.0)), tmp_path / "f", 2, renderer=r,
                progress=False)
    assert r.render_calls == 4  # re-rendered per value
    r = StandInRenderer()
    rep = sweep(job, SweepSpec("iso", (100.0, 800.0), pair=True, base_exposure_time_s=1 / 500),
                tmp_path / "p", 2, renderer=r, progress=False)
    assert r.render_calls == 2
    means = {}
    for iso, t in ((100, 1 / 500), (800, 1 / 4000)):
        d = tmp_path / "p" / f"iso={iso}"
        assert json.loads((d / "manifest.json").read_text())["ids"] == ["000000", "000001"]
        meta = json.loads((d / "meta" / "000001.json").read_text())
        assert meta["camera"]["exposure_time_s"] == pytest.approx(t)
        with rawpy.imread(str(d / "raw" / "000001.dng")) as raw:
            means[iso] = raw.raw_image_visible.astype(float).mean()
    assert means[800] == pytest.approx(means[100], rel=0.05)  # constant brightness


def test_failed_items_are_reported_and_a_rerun_finishes(tmp_path):
    job = build_job(width=32, height=24, spp=2, seed=2)
    ref = generate_dataset(job, tmp_path / "ref", 3, renderer=StandInRenderer(), progress=False)
    assert ref["manifest"] is not None
    flaky = StandInRenderer(fail_on={item_seed(2, 1)})
    rep = generate_dataset(job, tmp_path / "d", 3, renderer=flaky, progress=False)
    assert list(rep["failed"]) == ["000001"] and "simulated renderer crash" in rep["failed"]["000001"]
    assert rep["made"] == ["000000", "000002"] and rep["manifest"] is None
    assert not (tmp_path / "d" / "manifest.json").exists()
    rep = generate_dataset(job, tmp_path / "d", 3, renderer=flaky, progress=False)
    assert rep["made"] == ["000001"] and rep["kept"] == ["000000", "000002"]
    assert_same_tree(tmp_path / "ref", tmp_path / "d")


def test_a_folder_of_another_config_is_refused_unless_force(tmp_path):
    out = tmp_path / "d"
    generate_dataset(build_job(width=32, height=24, spp=2, seed=2), out, 1,
                     renderer=StandInRenderer(), progress=False)
    other = build_job(width=32, height=24, spp=2, seed=3)
    with pytest.raises(InputError, match="different config or seed"):
        generate_dataset(other, out, 1, renderer=StandInRenderer(), progress=False)
    rep = generate_dataset(other, out, 1, renderer=StandInRenderer(), progress=False, force=True)
    assert rep["manifest"]["seed"] == 3
    # more items extend the dataset; fewer than it holds are refused unless --force
    rep = generate_dataset(other, out, 3, renderer=StandInRenderer(), progress=False)
    assert rep["kept"] == ["000000"] and rep["made"] == ["000001", "000002"]
    with pytest.raises(InputError, match="beyond --n 2"):
        generate_dataset(other, out, 2, renderer=StandInRenderer(), progress=False)
    rep = generate_dataset(other, out, 2, renderer=StandInRenderer(), progress=False, force=True)
    assert sorted(p.name for p in (out / "meta").iterdir()) == ["000000.json", "000001.json"]


@pytest.mark.parametrize("extra, config, message", [
    (["--sensor", "nikon-d9"], None, "unknown sensor 'nikon-d9'"),
    ([], {"exposure": {"mode": "fixed", "iso": 50}}, "ISO 50 is outside the nikon-d3200 range"),
    ([], {"exposure": {"mode": "fixed", "exposure_time_s": -0.01}}, "must be positive"),
    (["--width", "33"], None, "even"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, extra, config, message):
    out = tmp_path / "never"
    args = ["generate", "--n", "2", "--out", str(out), *TINY, *extra]
    if config is not None:
        (tmp_path / "c.yaml").write_text(json.dumps(config))
        args += ["--config", str(tmp_path / "c.yaml")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1  # one sentence, no traceback
    assert not out.exists()


def test_bad_sweep_values_and_unwritable_output_exit_2(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["sweep", "--param", "exposure_time_s", "--values", "0.01,-1", "--scenes", "1",
                 "--out", str(out), *TINY]) == 2
    assert "exposure_time_s is '-1'; need a positive finite number" in capsys.readouterr().err
    assert main(["sweep", "--param", "iso", "--values", "100,25600", "--scenes", "1",
                 "--out", str(out), *TINY]) == 2
    assert "ISO 25600 is outside" in capsys.readouterr().err
    assert not out.exists()
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    assert main(["generate", "--n", "1", "--out", str(blocker / "d"), *TINY]) == 2
    assert "cannot create the output folder" in capsys.readouterr().err
    assert blocker.read_text() == "not a folder"


def test_ray_missing_says_how_to_install(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray":
            raise ImportError("No module named 'ray'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    from synth.dataset.runner import import_ray

    with pytest.raises(InputError, match=r"pip install 'rawsight\[distributed\]'"):
        import_ray()


def test_masks_agree_with_the_boxes_and_coco(clean):
    """masks/ID.png holds each labelled object's visible pixels under its meta id: the
    mask's pixel count is the label's visible_pixels, its bounding box the label's box, and
    coco.json's RLE decodes to the same pixels."""
    from rawsight_format.masks import decode_rle, read_mask

    coco = json.loads((clean / "coco.json").read_text())
    by_image = {}
    for ann in coco["annotations"]:
        by_image.setdefault(ann["image_id"], []).append(ann)
    checked = 0
    for image in coco["images"]:
        meta = json.loads((clean / "meta" / f"{image['rawsight_id']}.json").read_text())
        mask = read_mask(clean / meta["mask_file"], meta["width"], meta["height"])
        assert set(np.unique(mask).tolist()) <= {0} | {o["id"] for o in meta["objects"]}
        for obj, ann in zip(meta["objects"], by_image.get(image["id"], []), strict=True):
            ys, xs = np.nonzero(mask == obj["id"])
            assert len(xs) == obj["visible_pixels"] > 0
            assert [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1] == obj["box"]
            assert np.array_equal(decode_rle(ann["segmentation"]), (mask == obj["id"]))
            checked += 1
    assert checked >= 2, "the fixture has too few objects to check masks on"
